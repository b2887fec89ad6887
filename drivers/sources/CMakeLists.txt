# open_source("kind:argument"): the one factory for every FrameSource driver.
tt_add_library(sources
  SOURCES src/sources.cpp
  PUBLIC_LIBS tissuetrack::frame tissuetrack::replay
  PRIVATE_LIBS tissuetrack::v4l2 tissuetrack::libcamera tissuetrack::sim)

tt_add_test(sources_test
  SOURCES tests/sources_test.cpp
  LIBS tissuetrack::sources
  LABELS unit)
