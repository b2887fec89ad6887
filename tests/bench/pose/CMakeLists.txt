# Board detection and pose on synthetic board images.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d)
tt_add_bench(pose_bench
  SOURCES pose_bench.cpp ${TT_SOURCE_DIR}/components/pose/tests/synthetic_board.cpp
  LIBS tissuetrack::pose tissuetrack::rt opencv_imgproc opencv_calib3d)
