# Stepper throughput on one prepared model file, for profiling (`tissuetrack fem bench` is the full
# benchmark).
tt_add_bench(fem_step_bench SOURCES fem_step_bench.cpp LIBS tissuetrack::fem tissuetrack::config)
