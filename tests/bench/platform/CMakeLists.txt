# Platform benchmarks (print figures, assert nothing): replay decode throughput, simulated camera rate.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
tt_add_bench(replay_bench
  SOURCES replay_bench.cpp
  LIBS tissuetrack::replay tissuetrack::recorder tissuetrack::recording opencv_core opencv_imgcodecs)
tt_add_bench(sim_bench
  SOURCES sim_bench.cpp
  LIBS tissuetrack::sim)
target_compile_definitions(sim_bench PRIVATE TT_BENCH_CONFIG_DIR="${TT_CONFIG_DIR}")
tt_add_bench(sim_probe
  SOURCES sim_probe.cpp
  LIBS tissuetrack::sim)
target_compile_definitions(sim_probe PRIVATE TT_BENCH_CONFIG_DIR="${TT_CONFIG_DIR}")
