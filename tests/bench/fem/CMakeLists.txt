# Stepper throughput on one prepared model file, for profiling (`tissuetrack fem bench` is the full
# benchmark).
tt_add_bench(fem_step_bench SOURCES fem_step_bench.cpp LIBS tissuetrack::fem tissuetrack::config)
# fem solve against CalculiX on the same ~20k-element kidney deck, timed in one run.
tt_add_bench(fem_ccx_bench SOURCES fem_ccx_bench.cpp LIBS tissuetrack::fem tissuetrack::config)
