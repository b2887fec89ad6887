# The surgical console's composition root: DDS readers, status line, rendering, recording.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs highgui videoio)
tt_add_library(console
  SOURCES src/console.cpp src/render.cpp
  PUBLIC_LIBS tissuetrack::publish opencv_core
  PRIVATE_LIBS opencv_imgproc opencv_imgcodecs opencv_highgui opencv_videoio)
