# The stepper's tests, validation and benchmark (model preparation has its own prepare.cmake).
tt_add_test(fem_model_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tests/model_test.cpp
  LIBS tissuetrack::fem
  LABELS unit)

# The element loop is vectorised over elements (omp simd, no OpenMP runtime) and may use FMA. Without
# errno from sqrt (never read) the von Mises variant vectorises too, instead of running scalar.
target_compile_options(tt_fem PRIVATE -fopenmp-simd)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/stepper_kernels.cpp
  PROPERTIES COMPILE_OPTIONS "-ffp-contract=fast;-fno-math-errno")
if(SANITIZER)
  # ifunc resolvers run before the sanitizer runtimes are initialised: use the portable loop there.
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/src/stepper_kernels.cpp APPEND PROPERTY
    COMPILE_DEFINITIONS TT_FEM_NO_CLONES)
endif()

tt_add_test(fem_stepper_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tests/stepper_test.cpp
  LIBS tissuetrack::fem
  LABELS unit rt)

tt_add_test(fem_neo_hookean_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tests/neo_hookean_test.cpp
  LIBS tissuetrack::fem
  LABELS unit)

tt_add_test(fem_inp_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tests/inp_test.cpp
  LIBS tissuetrack::fem
  LABELS unit)

tt_add_test(fem_solve_cli_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tests/solve_cli_test.cpp
  LIBS tissuetrack::fem
  LABELS integration
  TIMEOUT 120)
if(TARGET fem_solve_cli_test)
  add_dependencies(fem_solve_cli_test tissuetrack)
  target_include_directories(fem_solve_cli_test PRIVATE ${TT_SOURCE_DIR}/components/labelling/tests)
  target_compile_definitions(fem_solve_cli_test PRIVATE TT_TISSUETRACK_EXE="$<TARGET_FILE:tissuetrack>")
endif()

tt_add_test(fem_modes_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tests/modes_test.cpp
  LIBS tissuetrack::fem
  LABELS unit)

# Zero allocations in the real-time calls, with rt's counting allocator (absent in sanitizer builds,
# which interpose the allocator themselves).
if(NOT SANITIZER)
  tt_add_test(fem_alloc_test
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tests/alloc_test.cpp
    LIBS tissuetrack::fem tissuetrack::alloc_guard
    LABELS unit rt)
endif()

tt_add_test(fem_relaxation_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tests/relaxation_test.cpp
  LIBS tissuetrack::fem
  LABELS unit rt)
