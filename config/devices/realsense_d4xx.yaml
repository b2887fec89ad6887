# Intel RealSense D415/D435/D455 over UVC (no librealsense): the depth node streams Z16, the colour
# node YUYV. Find the nodes with `tissuetrack record --list-devices` (the D4xx exposes several; the
# depth node lists Z16, the colour node YUYV at 640x480).
# Use: tissuetrack record --source v4l2:config/devices/realsense_d4xx.yaml --out DIR
camera:
  depth:
    device: /dev/video0
    fourcc: Z16
    width: 640
    height: 480
    fps: 30
  colour:
    device: /dev/video4
    fourcc: YUYV
    width: 640
    height: 480
    fps: 30
  depth_units_per_m: 1000      # D4xx default depth unit: 1 mm
  pairing_tolerance: 0.010     # s; both streams run on the same camera clock
  # calibration: d435_camera.yaml   # colour + depth_camera intrinsics and depth_to_colour, see docs/cameras.md
