# Offline runs over recordings (pose, tracker) and their errors against the recording's truth;
# the recordings as label training data.
tt_add_library(evaluation
  SOURCES src/surface_truth.cpp src/error_stats.cpp src/recording_run.cpp src/label_frames.cpp
  PUBLIC_LIBS tissuetrack::tracking tissuetrack::recording tissuetrack::labelling tissuetrack::fem tissuetrack::json
  PRIVATE_LIBS tissuetrack::replay tissuetrack::sources)

tt_add_test(evaluation_test
  SOURCES tests/evaluation_test.cpp tests/handmade_recording.cpp ${TT_SOURCE_DIR}/components/correspondence/tests/synthetic_scene.cpp
          ${TT_SOURCE_DIR}/components/pose/tests/synthetic_board.cpp
  LIBS tissuetrack::evaluation tissuetrack::recorder tissuetrack::json opencv_imgproc
  LABELS integration
  TIMEOUT 120)

tt_add_test(vision_cli_test
  SOURCES tests/cli_test.cpp tests/handmade_recording.cpp ${TT_SOURCE_DIR}/components/correspondence/tests/synthetic_scene.cpp
          ${TT_SOURCE_DIR}/components/pose/tests/synthetic_board.cpp
  LIBS tissuetrack::evaluation tissuetrack::recorder tissuetrack::json opencv_imgproc
  LABELS integration
  TIMEOUT 120)
if(TARGET vision_cli_test)
  add_dependencies(vision_cli_test tissuetrack)
  target_compile_definitions(vision_cli_test PRIVATE TT_TISSUETRACK_EXE="$<TARGET_FILE:tissuetrack>")
endif()

# On the simulated recordings of the sim_recordings fixture (tests/recordings); each test skips with
# the reason when a recording is missing.
tt_add_test(vision_sim_test
  SOURCES tests/sim_test.cpp
  LIBS tissuetrack::evaluation
  LABELS validation
  TIMEOUT 600)
if(TARGET vision_sim_test)
  set(_vision_sim_props ${CMAKE_CURRENT_BINARY_DIR}/vision_sim_test_fixture.cmake)
  file(WRITE ${_vision_sim_props}
    "foreach(_t IN LISTS vision_sim_test_TESTS)\n"
    "  set_tests_properties(\"\${_t}\" PROPERTIES FIXTURES_REQUIRED sim_recordings\n"
    "    ENVIRONMENT \"TT_RECORDINGS_DIR=${CMAKE_BINARY_DIR}/recordings\")\n"
    "endforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_vision_sim_props})
endif()
