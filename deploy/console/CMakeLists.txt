# The surgical console's composition root: DDS readers, status line, rendering, recording.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs highgui videoio calib3d)
tt_add_library(console
  SOURCES src/console.cpp src/render.cpp src/layout.cpp src/text_fit.cpp src/display_rules.cpp
  PUBLIC_LIBS tissuetrack::publish tissuetrack::labelling opencv_core
  PRIVATE_LIBS tissuetrack::json opencv_calib3d opencv_imgproc opencv_imgcodecs opencv_highgui opencv_videoio)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()
