# TUM RGB-D benchmark, Freiburg 2 sequences (rgbd_dataset_freiburg2_*): published colour calibration.
width: 640
height: 480
fx: 520.9
fy: 521.0
cx: 325.1
cy: 249.7
distortion: [0.2312, -0.7849, -0.0033, -0.0001, 0.9172]
depth_scale: 5000
