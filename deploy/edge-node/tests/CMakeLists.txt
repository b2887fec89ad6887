# Tests of the edge node. Short ones run on a synthetic recording made at test time; the timing
# tests replay the simulated recordings of the sim_recordings fixture in live mode.
set(_tt_node_fixture synthetic_recording.cpp ${PROJECT_SOURCE_DIR}/components/correspondence/tests/synthetic_scene.cpp)
set(_tt_node_libs tissuetrack::edge_node tissuetrack::fem tissuetrack::recorder tissuetrack::replay tissuetrack::pose
    tissuetrack::rt tissuetrack::correspondence tissuetrack::json)

tt_add_test(edge_node_health_rule_test
  SOURCES health_rule_test.cpp
  LIBS tissuetrack::edge_node
  LABELS unit)

tt_add_test(edge_node_test
  SOURCES node_test.cpp ${_tt_node_fixture} ${PROJECT_SOURCE_DIR}/platform/service/tests/manager_socket.cpp
  LIBS ${_tt_node_libs}
  LABELS integration
  TIMEOUT 300)

if(NOT SANITIZER)
  tt_add_test(edge_node_alloc_test
    SOURCES alloc_test.cpp ${_tt_node_fixture}
    LIBS ${_tt_node_libs} tissuetrack::alloc_guard
    LABELS integration rt
    TIMEOUT 300)
endif()

# Timing-deadline tests: one ctest entry per scene and kind, on the simulated recordings.
if(TT_BUILD_TESTS)
  add_executable(edge_node_timing_test timing_test.cpp)
  target_link_libraries(edge_node_timing_test PRIVATE ${_tt_node_libs} GTest::gtest GTest::gtest_main Threads::Threads)
  tt_apply_defaults(edge_node_timing_test)
  foreach(scene kidney sponge brain)
    add_test(NAME edge_node_timing_live_${scene}
             COMMAND edge_node_timing_test --gtest_filter=Timing.LiveReplayKeepsTheFrameDeadline)
    # A host outside the envelope in every run makes the test say SKIPPED with its figures.
    set_tests_properties(edge_node_timing_live_${scene} PROPERTIES LABELS timing TIMEOUT 240
      SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]"
      FIXTURES_REQUIRED sim_recordings
      ENVIRONMENT "TT_RECORDING=${CMAKE_BINARY_DIR}/recordings/${scene};TT_SCENE=${scene}")
  endforeach()
  add_test(NAME edge_node_timing_faults_kidney COMMAND edge_node_timing_test --gtest_filter=Timing.FaultsDegradeAndRecover)
  add_test(NAME edge_node_determinism_kidney COMMAND edge_node_timing_test --gtest_filter=Timing.FastReplaysAreBitIdenticalAlsoAcrossFemThreads)
  set_tests_properties(edge_node_timing_faults_kidney edge_node_determinism_kidney PROPERTIES LABELS timing TIMEOUT 300
    FIXTURES_REQUIRED sim_recordings
    ENVIRONMENT "TT_RECORDING=${CMAKE_BINARY_DIR}/recordings/kidney;TT_SCENE=kidney")
endif()

# Tests that run the tissuetrack executable (TT_TISSUETRACK_BIN) in child processes.
function(tt_add_node_cli_test name source timeout)
  tt_add_test(${name} SOURCES ${source} ${_tt_node_fixture} LIBS ${_tt_node_libs} LABELS integration TIMEOUT ${timeout})
  if(TARGET ${name})
    target_compile_definitions(${name} PRIVATE TT_TISSUETRACK_BIN="$<TARGET_FILE:tissuetrack>")
    add_dependencies(${name} tissuetrack)
  endif()
endfunction()

# The demo command line: its recording loops for the duration asked.
tt_add_node_cli_test(edge_node_demo_cli_test demo_cli_test.cpp 300)
# Node and console in two processes over DDS (loopback, own domain).
tt_add_node_cli_test(edge_node_console_test node_console_test.cpp 120)
