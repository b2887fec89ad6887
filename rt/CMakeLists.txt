tt_add_library(rt PUBLIC_LIBS Threads::Threads)
