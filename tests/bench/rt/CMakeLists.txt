tt_add_bench(rt_bench SOURCES rt_bench.cpp LIBS tissuetrack::rt)
