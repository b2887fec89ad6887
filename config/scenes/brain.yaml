# Simulated scene: the calf brain phantom on the marker board, pressed by the 15 mm indenter.
# Lengths in m, times in s, angles in deg.
name: brain
phantom:
  surface: phantoms/brain.off
  material: brain
  truth_refinement: 4
  truth_law: neo_hookean           # law of the truth FEM; the tracker keeps materials.yaml's law
board: board.yaml
tool:
  diameter: 0.015                  # m (seed: 15 mm tool)
  head_length: 0.03
  shaft_diameter: 0.006
  shaft_length: 0.15
  edge_radius: 0.003               # m, rounded rim of the flat tip
  approach: 0.002                  # m above the surface between presses
kinematics:                        # the robot's own estimate of the tool pose -> tool.txt
  offset_translation: 0.0005       # m, hand-eye calibration residual, fixed per recording (seeded direction)
  offset_rotation: 0.2             # deg, about a seeded axis through the tip
  jitter_translation: 0.0001       # m, per frame and axis (1 sigma)
  jitter_rotation: 0.05            # deg, per frame and axis (1 sigma)
presses:                           # red, yellow, orange level (force vs depth: drivers/sim/README.md)
  - {start: 0.15, down: 1.3, hold: 0.25, up: 0.7, depth: 0.010, position: [0.0, 0.0]}
  - {start: 3.0, down: 0.7, hold: 0.3, up: 0.5, depth: 0.003, position: [0.018, 0.010], tilt: 12, tilt_azimuth: 90}
  - {start: 4.7, down: 0.9, hold: 0.3, up: 0.6, depth: 0.006, position: [-0.020, -0.008]}
press_jitter:                      # seeded variation (--seed): different seeds, different presses
  position: 0.003                  # m, up to +-3 mm in x and y
  depth: 0.1                       # depth scaled by 1 +- 0.1
  speed: 0.15                      # down/up speed scaled by 1 +- 0.15
  tilt: 4                          # deg added to the tilt, up to +-4
camera:
  intrinsics: camera.yaml
  fps: 30
  distance: 0.65
  elevation: 65
  azimuth: -80
  orbit: 0.0
appearance:
  tissue: [0.62, 0.66, 0.80]       # BGR: pale pink-grey
