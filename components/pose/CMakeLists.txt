# Camera pose in the board frame from an ArUco / ChArUco marker board (or a recorded trajectory).
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc calib3d aruco)
tt_add_library(pose
  SOURCES src/board.cpp src/pose_estimator.cpp src/edge_lines.cpp
  PUBLIC_LIBS Eigen3::Eigen tissuetrack::frame tissuetrack::config opencv_core opencv_aruco
  PRIVATE_LIBS opencv_imgproc opencv_calib3d)

tt_add_test(pose_test
  SOURCES tests/board_test.cpp tests/pose_estimator_test.cpp tests/synthetic_board.cpp
  LIBS tissuetrack::pose opencv_imgproc opencv_calib3d
  LABELS unit)

