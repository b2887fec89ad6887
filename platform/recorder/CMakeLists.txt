# Writes frames from any FrameSource into a crash-safe recording.
tt_add_library(recorder
  SOURCES src/recorder.cpp
  PUBLIC_LIBS tissuetrack::frame tissuetrack::recording)

tt_add_test(recorder_test
  SOURCES tests/recorder_test.cpp
  LIBS tissuetrack::recorder tissuetrack::replay tissuetrack::recording
  LABELS unit)

tt_add_test(stereo_recorder_test
  SOURCES tests/stereo_recorder_test.cpp
  LIBS tissuetrack::recorder tissuetrack::replay tissuetrack::recording
  LABELS unit)
