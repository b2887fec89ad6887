# Model preparation (tissuetrack prepare). Lengths in metres; fractions are of the smallest
# bounding-box extent of the model.
prepare:
  meshing:
    quality_radius_edge: 1.3     # TetGen -q (radius-edge ratio bound)
    auto_volume_divisor: 2500    # without --max-tet-volume: max tet volume = enclosed volume / this
    preserve_surface: true       # TetGen -Y: keep the input surface; false (--refine-surface) refines it too
    timeout_s: 300               # TetGen runs in a child process killed after this long
  time_step_safety: 0.5          # fraction of the critical time step the stepper uses
  fixed_support:
    plane_tolerance_m: 0.0001    # nodes within this of the lowest z form the "fixed" set
  keypoints:
    spacing_m: 0.006             # Poisson-disk spacing of the surface samples
    bbox_margin_m: 0.003         # drop keypoints this close to the bounding box ...
    bbox_faces: 2                # ... to at least this many of its faces (2: edges and corners)
  obb:
    half_width_fraction: 0.05          # both boxes, across the normal
    test1_half_height_fraction: 0.03   # OBB test 1 (no-deformation check)
    test2_depth_fraction: 0.4          # OBB test 2 search depth along the inward normal
