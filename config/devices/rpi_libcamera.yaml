# A Raspberry Pi camera through libcamera for colour, with depth from a USB depth camera's Z16 node
# registered into the Pi camera with the calibration (depth_camera + depth_to_colour).
# Use: tissuetrack record --source libcamera:config/devices/rpi_libcamera.yaml --out DIR
camera:
  libcamera:
    camera_id: ""              # empty: the first camera; ids come from --list-devices
    role: viewfinder
    pixel_format: RGB888
    width: 640
    height: 480
    buffer_count: 4
  depth:
    device: /dev/video0
    fourcc: Z16
    width: 640
    height: 480
    fps: 30
  depth_units_per_m: 1000
  pairing_tolerance: 0.020     # s; two independent clocks (both CLOCK_MONOTONIC)
  # calibration: rpi_plus_depth.yaml   # required for a meaningful depth registration
