# Simulated scene: the sponge block (60 x 40 x 20 mm) on the marker board, pressed three times by
# the 15 mm flat indenter. Lengths in m, times in s, angles in deg. Format: drivers/sim/README.md.
name: sponge
phantom:
  surface: phantoms/sponge.off     # relative to the configuration directory
  material: sponge                 # config/materials.yaml
  truth_refinement: 4              # truth FEM mesh: at least 4x the tracker model's elements
  truth_law: neo_hookean           # law of the truth FEM; the tracker keeps materials.yaml's law
board: board.yaml                  # marker board and where the model lies on it
tool:
  diameter: 0.008                  # m, flat cylindrical indenter (seed: 8 mm tool)
  head_length: 0.03                # m
  shaft_diameter: 0.005            # m
  shaft_length: 0.15               # m
  edge_radius: 0.002               # m, rounded rim of the flat tip
  approach: 0.002                  # m above the surface between presses
kinematics:                        # the robot's own estimate of the tool pose -> tool.txt
  offset_translation: 0.0005       # m, hand-eye calibration residual, fixed per recording (seeded direction)
  offset_rotation: 0.2             # deg, about a seeded axis through the tip
  jitter_translation: 0.0001       # m, per frame and axis (1 sigma)
  jitter_rotation: 0.05            # deg, per frame and axis (1 sigma)
presses:                           # red, yellow, orange level (force vs depth: drivers/sim/README.md)
  - {start: 0.15, down: 1.3, hold: 0.25, up: 0.7, depth: 0.0100, position: [0.0, 0.0]}
  - {start: 3.0, down: 0.7, hold: 0.3, up: 0.5, depth: 0.0030, position: [-0.014, 0.006], tilt: 10, tilt_azimuth: 180}
  - {start: 4.7, down: 0.9, hold: 0.3, up: 0.6, depth: 0.0063, position: [0.014, -0.005]}
press_jitter:                      # seeded variation (--seed): different seeds, different presses
  position: 0.003                  # m, up to +-3 mm in x and y
  depth: 0.05                      # depth scaled by 1 +- 0.05 (the red press: 9.5-10.5 mm)
  speed: 0.15                      # down/up speed scaled by 1 +- 0.15
  tilt: 4                          # deg added to the tilt, up to +-4
camera:
  intrinsics: camera.yaml          # 640x480, no distortion
  fps: 30
  distance: 0.50                   # m from the target
  elevation: 60                    # deg above the board plane
  azimuth: -90                     # deg about the board normal (from board +x)
  orbit: 0.0                       # deg/s; non-zero: the camera moves slowly around the target
noise:
  axial_base: 0.0                  # m
  axial_per_m2: 1.5e-3             # 1/m: sigma_z = 1.5e-3 z^2 (Kinect-class, Khoshelham & Elberink 2012)
  grazing_max: 78                  # deg
  edge_jump: 0.01                  # m
  edge_px: 1
  dropout: 0.005
  colour_sigma: 1.5
appearance:
  tissue: [0.45, 0.75, 0.85]       # BGR 0..1: a yellow sponge
