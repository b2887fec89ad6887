# Replays a TUM RGB-D recording through the FrameSource interface.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
tt_add_library(replay
  SOURCES src/replay_source.cpp src/preloaded_source.cpp src/stereo_replay_source.cpp
  PUBLIC_LIBS tissuetrack::frame tissuetrack::recording tissuetrack::rt Threads::Threads)

tt_add_test(replay_test
  SOURCES tests/replay_test.cpp
  LIBS tissuetrack::replay tissuetrack::recording opencv_core opencv_imgcodecs
  LABELS unit)
if(TARGET replay_test)
  target_compile_definitions(replay_test PRIVATE TT_TEST_CONFIG_DIR="${TT_CONFIG_DIR}")
endif()
