# The recording format: TUM RGB-D index files, camera.yaml, PNG frame coding, ground truth, checked I/O.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
tt_add_library(recording
  SOURCES src/index_file.cpp src/camera_file.cpp src/stereo_file.cpp src/frame_codec.cpp src/file_io.cpp src/truth.cpp
          src/tool_file.cpp
  PUBLIC_LIBS tissuetrack::frame
  PRIVATE_LIBS tissuetrack::config opencv_core opencv_imgproc opencv_imgcodecs)

tt_add_test(recording_test
  SOURCES tests/index_file_test.cpp tests/camera_file_test.cpp tests/frame_codec_test.cpp tests/file_io_test.cpp
          tests/truth_test.cpp tests/tool_file_test.cpp tests/stereo_file_test.cpp
  LIBS tissuetrack::recording opencv_core opencv_imgcodecs
  LABELS unit)
