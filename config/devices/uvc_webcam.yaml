# A generic UVC webcam (colour only; depth is NaN). Most webcams offer YUYV at low rates and MJPG
# at 30 fps for 1280x720 and above; MJPG is decoded on the capture thread.
# Use: tissuetrack record --source v4l2:config/devices/uvc_webcam.yaml --out DIR
camera:
  colour:
    device: /dev/video0
    fourcc: MJPG
    width: 1280
    height: 720
    fps: 30
  strict_format: false   # accept (and convert) another supported format if the driver insists
