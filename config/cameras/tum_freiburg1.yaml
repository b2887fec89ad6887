# TUM RGB-D benchmark, Freiburg 1 sequences (rgbd_dataset_freiburg1_*): the colour camera's
# calibration published with the dataset; depth is registered to colour in the ROS bags' images.
width: 640
height: 480
fx: 517.3
fy: 516.5
cx: 318.6
cy: 255.3
distortion: [0.2624, -0.9531, -0.0054, 0.0026, 1.1633]
depth_scale: 5000
