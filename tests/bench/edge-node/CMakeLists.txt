# The whole node per model size: how large a model keeps 30 Hz with a trusted force.
tt_add_bench(edge_node_bench
  SOURCES edge_node_bench.cpp
  LIBS tissuetrack::edge_node tissuetrack::fem)
target_compile_definitions(edge_node_bench PRIVATE TT_DEFAULT_RECORDING="${CMAKE_BINARY_DIR}/recordings/kidney")
