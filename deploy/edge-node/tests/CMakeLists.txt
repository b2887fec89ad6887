# Tests of the edge node. Short ones run on a synthetic recording made at test time; the timing
# tests replay the simulated recordings of the sim_recordings fixture in live mode.
set(_tt_node_fixture synthetic_recording.cpp ${PROJECT_SOURCE_DIR}/components/correspondence/tests/synthetic_scene.cpp)
set(_tt_node_libs tissuetrack::edge_node tissuetrack::fem tissuetrack::recorder tissuetrack::replay tissuetrack::pose
    tissuetrack::rt tissuetrack::correspondence)

tt_add_test(edge_node_test
  SOURCES node_test.cpp ${_tt_node_fixture}
  LIBS ${_tt_node_libs}
  LABELS integration
  TIMEOUT 300)
