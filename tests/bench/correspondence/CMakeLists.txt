# Keypoint correspondences per frame: crop, index (grid and octree), OBB tests.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
tt_add_bench(correspondence_bench
  SOURCES correspondence_bench.cpp ${TT_SOURCE_DIR}/components/correspondence/tests/synthetic_scene.cpp
          ${TT_SOURCE_DIR}/components/pose/tests/synthetic_board.cpp
  LIBS tissuetrack::correspondence tissuetrack::pose tissuetrack::replay tissuetrack::recording opencv_imgproc)
