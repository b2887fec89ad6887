# Offline runs over recordings (pose, tracker) and their errors against the recording's truth;
# the recordings as label training data.
tt_add_library(evaluation
  SOURCES src/surface_truth.cpp src/error_stats.cpp src/recording_run.cpp src/label_frames.cpp
  PUBLIC_LIBS tissuetrack::tracking tissuetrack::recording tissuetrack::labelling tissuetrack::fem
  PRIVATE_LIBS tissuetrack::replay)

tt_add_test(evaluation_test
  SOURCES tests/evaluation_test.cpp tests/handmade_recording.cpp ../correspondence/tests/synthetic_scene.cpp
          ../pose/tests/synthetic_board.cpp
  LIBS tissuetrack::evaluation tissuetrack::recorder opencv_imgproc
  LABELS integration
  TIMEOUT 120)

tt_add_test(vision_cli_test
  SOURCES tests/cli_test.cpp tests/handmade_recording.cpp ../correspondence/tests/synthetic_scene.cpp
          ../pose/tests/synthetic_board.cpp
  LIBS tissuetrack::evaluation tissuetrack::recorder opencv_imgproc
  LABELS integration
  TIMEOUT 120)
if(TARGET vision_cli_test)
  add_dependencies(vision_cli_test tissuetrack)
  target_compile_definitions(vision_cli_test PRIVATE TT_TISSUETRACK_EXE="$<TARGET_FILE:tissuetrack>")
endif()
