# open_source("kind:argument"): the one factory for every FrameSource driver.
tt_add_library(sources
  SOURCES src/sources.cpp src/stereo_depth_source.cpp
  PUBLIC_LIBS tissuetrack::frame tissuetrack::replay tissuetrack::recording
  PRIVATE_LIBS tissuetrack::v4l2 tissuetrack::libcamera tissuetrack::sim tissuetrack::stereo)

tt_add_test(sources_test
  SOURCES tests/sources_test.cpp
  LIBS tissuetrack::sources
  LABELS unit)

# The stereo depth source on synthetic pairs of a known disparity (components/stereo's generator).
tt_add_test(stereo_depth_test
  SOURCES tests/stereo_depth_test.cpp ${TT_SOURCE_DIR}/components/stereo/tests/synthetic.cpp
  LIBS tissuetrack::sources tissuetrack::stereo
  LABELS unit)
if(TARGET stereo_depth_test)
  target_include_directories(stereo_depth_test PRIVATE ${TT_SOURCE_DIR}/components/stereo/tests)
endif()
