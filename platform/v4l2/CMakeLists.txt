# V4L2 camera driver: discovery, negotiation, mmap streaming, conversions, RGB-D pairing and
# registration, plus an in-memory fake device for tests.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)

tt_add_library(v4l2
  SOURCES
    src/camera_config.cpp
    src/capture_node.cpp
    src/convert.cpp
    src/device.cpp
    src/discovery.cpp
    src/fake_device.cpp
    src/latest.cpp
    src/registration.cpp
    src/spec.cpp
    src/v4l2_source.cpp
  PUBLIC_LIBS tissuetrack::frame tissuetrack::config tissuetrack::rt Threads::Threads
  PRIVATE_LIBS opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d)
target_include_directories(tt_v4l2 SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

tt_add_test(v4l2_test
  SOURCES tests/convert_test.cpp tests/fake_device_test.cpp tests/registration_test.cpp tests/config_test.cpp
  LIBS tissuetrack::v4l2 opencv_core opencv_imgproc opencv_imgcodecs
  LABELS unit
  TIMEOUT 60)
if(TARGET v4l2_test)
  target_include_directories(v4l2_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()

tt_add_test(v4l2_live_test
  SOURCES tests/live_test.cpp
  LIBS tissuetrack::v4l2
  LABELS integration
  TIMEOUT 60)
