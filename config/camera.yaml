# Default camera model: a Kinect/RealSense-class RGB-D camera at 640x480 with depth registered to
# colour (the simulated camera uses it unless a scene says otherwise). Format: docs/recording-format.md.
width: 640        # px
height: 480       # px
fx: 525.0         # px
fy: 525.0         # px
cx: 319.5         # px
cy: 239.5         # px
distortion: [0, 0, 0, 0, 0]   # k1, k2, p1, p2, k3 (OpenCV order)
depth_scale: 5000             # depth PNG units per metre (TUM convention: 5000 = 0.2 mm)
