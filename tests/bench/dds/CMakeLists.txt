tt_add_bench(dds_latency_bench SOURCES dds_latency_bench.cpp LIBS tissuetrack::publish)
target_include_directories(dds_latency_bench PRIVATE ${TT_SOURCE_DIR}/tests/integration/dds)
target_compile_definitions(dds_latency_bench PRIVATE TT_CYCLONE_XML="${TT_CONFIG_DIR}/cyclonedds.xml")
