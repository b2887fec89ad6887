# The online labeller per frame (features, mixture, level).
tt_add_bench(labelling_bench SOURCES labeller_bench.cpp LIBS tissuetrack::labelling)
