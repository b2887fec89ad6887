width: 640
height: 480
fx: 525
fy: 525
cx: 319.5
cy: 239.5
depth_to_colour:
  rotation: [1, 0, 0, 0, 1, 0, 0, 0, 1]
  translation: [0.025, 0, 0]
