tt_add_library(rt
  SOURCES
    src/clock.cpp
    src/fork_join.cpp
    src/host_probe.cpp
    src/process_setup.cpp
    src/scheduler.cpp
    src/stats.cpp
    src/system_info.cpp
    src/task_table.cpp
    src/tuning.cpp
  PUBLIC_LIBS Threads::Threads)

# Allocation counter for zero-allocation tests. Interposes malloc/free and operator new/delete, so
# it is linked only into tests (never into the tissuetrack executable: not registered with
# tt_add_library) and cannot be combined with ASan/TSan, which interpose the same functions.
if(NOT SANITIZER)
  add_library(tt_alloc_guard STATIC alloc_guard/src/allocation_counter.cpp)
  target_include_directories(tt_alloc_guard PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/alloc_guard/include)
  tt_apply_defaults(tt_alloc_guard)
  add_library(tissuetrack::alloc_guard ALIAS tt_alloc_guard)
endif()

tt_add_test(rt_test
  SOURCES
    tests/clock_test.cpp
    tests/fixed_pool_test.cpp
    tests/fork_join_test.cpp
    tests/host_probe_test.cpp
    tests/latest_test.cpp
    tests/mailbox_test.cpp
    tests/scheduler_test.cpp
    tests/spsc_queue_test.cpp
    tests/stats_test.cpp
    tests/tuning_test.cpp
  LIBS tissuetrack::rt
  LABELS unit rt)

tt_add_test(rt_timing_test
  SOURCES tests/timing_test.cpp
  LIBS tissuetrack::rt
  LABELS timing
  TIMEOUT 60)

if(NOT SANITIZER)
  tt_add_test(rt_alloc_test
    SOURCES tests/allocation_test.cpp
    LIBS tissuetrack::rt tissuetrack::alloc_guard
    LABELS unit rt)
endif()
