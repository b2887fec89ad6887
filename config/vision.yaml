# Vision front end: camera pose from the marker board, and keypoint correspondences.
pose:
  source: markers               # markers (ArUco board in the colour image) or groundtruth (groundtruth.txt)
  corner_refinement: edges      # none | subpix | contour | apriltag | edges (decisions 0451, 0456)
  subpix_window_px: 3           # px, half window of the sub-pixel corner search (also the start of edges)
  edge_half_profile_px: 2.5     # px, edges: search this far either side of each marker edge
  threshold_window_min_px: 7    # px, adaptive-threshold windows tried by the detector
  threshold_window_max_px: 7
  threshold_window_step_px: 10
  min_markers: 4                # board markers needed for a valid pose
  max_reprojection_px: 1.5      # px, RMS over all corners used
  refine_detected: true         # look again for board markers the first pass missed
  max_time_offset_s: 0.02       # s, groundtruth source: nearest pose must be this close

correspondence:
  crop_margin_m: 0.010          # m, around the model's bounding box
  pixel_stride: 1               # use every n-th depth pixel
  min_depth_m: 0.02             # m, readings outside [min, max] are ignored (a stereo endoscope works at 60-100 mm)
  max_depth_m: 3.0
  max_view_angle_deg: 75        # deg, keypoint normal vs direction to the camera
  occlusion_tolerance_m: 0.006  # m, measured depth this much nearer than the keypoint: hidden
  occlusion_window_px: 1        # px, half window for the measured depth at the keypoint
  deepest_count: 3              # OBB test 2: median of this many deepest points
  plane_band_m: 0.003           # m, plane refinement through points this close to the deepest (0: off)
  rest_targets: true            # send OBB-test-1 keypoints as anchors at their rest position
  octree_resolution_m: 0        # m, 0: twice the OBB half width
  test2_outward_m: 0            # m, 0: OBB test 2 starts at the top of OBB test 1
  deepest_first: false          # true: OBB test 2 before test 1, so the tool wall cannot pass for rest tissue (decision 0455)
  rest_conflict_slope: 0.1      # drop rest anchors a deformed target at distance d is deeper than test-1 half height + this x d (0: off; decision 0458: 0.1 measured)
  hidden_tool_targets: true     # hidden keypoints: deformed target from the lowest surface in the tall box (the tool wall at the tissue), when below the small box
  tool_kinematics: true         # frames with the robot's kinematic tool pose: surface nodes under the tool follow its face (decision 0459)
  tool_contact_margin_m: 0      # m, a rest position must lie this deep inside the tool to be driven by it
  rim_deformed_targets: false   # false: no deformed visual target on a node sharing an element with a tool-driven one (the steep wall at the tool's rim; the FEM carries it; decision 0461)
  tool_mask_margin_m: 0         # m, depth points within this of the instrument at its kinematic pose are its wall, not tissue (0: off; decision 0460)
  search: grid                  # grid (preallocated, no allocation per frame) | octree (PCL; decision 0457)

tracking:
  support_set: fixed            # model node set held at rest (the supporting plane)
  min_steps_per_frame: 16       # FEM steps per frame at least ...
  max_steps_per_frame: 4000     # ... and at most (a frame that hits this is reported unsettled)
  steps_per_check: 16           # steps between settle checks at most; a check comes right after each error bound of the stepper (taken over 16-step blocks, after a ramp)
  relaxation: quasi_static      # quasi_static (fictitious masses: equilibrium in the fewest steps, decision 0204) | dynamic (physical masses)
  mass_safety: 1.25             # quasi-static: frequency margin of the fictitious masses for stiffening under stretch (>= 1)
  stiffening_det_f: 0.8         # quasi-static: below this det F an element's nodes get heavier fictitious masses, (0.8 / det F)^exponent ...
  stiffening_exponent: 2.0     # ... so compressed, stiffened elements do not overshoot and invert (decision 0307)
  max_mass_scale: 64            # ... at most this factor
  stiffening_interval_steps: 8  # ... updated every this many steps, in the node (24 a tick) as in `track` (decision 0307)
  contact_rounds: 4             # times per frame surface nodes moved into the tool join it and the FEM relaxes on (decision 0307)
  contact_while_relaxing: true  # look for them at every settle check after the frame's minimum steps, not only on settled states (decision 0307 amendment: deep frames 96-160 -> 64-96 steps)
  sliding_contact_fallback: true  # after the FEM failed under the tool: the tool's nodes held along its axis only until the press ends (decision 0459, second amendment)
  settle_residual: 0.1          # out-of-balance force / driving force below which a frame is settled (quasi-static: a force error < 1%, decision 0204)
  settle_tolerance_m: 5.0e-4    # m; quasi-static: and the estimated distance to equilibrium this small (a bound 5-17x the true error: 0.03-0.1 mm; decision 0204, 0307)
  settle_max_speed_m_per_s: 0.001  # m/s; dynamic: and the free nodes this still: sqrt(2 KE / mass)
  settle_rest_displacement_m: 1.0e-4  # m; no node displaced more than this: near rest, the residual (a ratio of vanishing forces) is not asked
  ramp_steps: 40                # new targets blend in over this many steps (quasi-static: 20 carry a 4 mm press from rest without inversion)
  ramp_full_jump_m: 0.004       # m; a set whose largest node jump is smaller ramps in proportionally faster (targets move at most 0.1 mm a step; 0: always ramp_steps; decision 0204)
  mode_keypoint_share: 0.25     # quasi-static: share of the keypoints facing away from the support held, with it, when the damping's slowest mode is estimated (0: the support alone; decision 0204)
  damping: slowest_mode         # model (stepper's size/wave-speed estimate) | slowest_mode (critical damping of the lowest mode on the support)
  fem_threads: 2                # stepper threads including the caller

tool_registration:              # the robot's tool pose corrected by the instrument the depth camera sees (decision 0462)
  enabled: true
  gate_m: 0.0015                # m, depth points within this of the instrument's surface are its own
  memory_frames: 300            # frames over which the hand-eye calibration residual is taken as constant
  prior_points: 30              # points a direction needs before its estimate moves away from zero
  max_offset_m: 0.003           # m, a longer estimate is not applied (kinematics or camera off by more than a calibration residual)
  pixel_stride: 1
  kinematic_jitter_m: 1.0e-4    # m, the kinematics' frame-to-frame noise (1 sigma per axis): each frame is also moved by its own points, weighed against it (0: off) ...
  estimate_kinematic_jitter: true  # ... learnt from the frames, starting from that value
