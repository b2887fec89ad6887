# The level type alone, header-only, for the publisher (tissuetrack/labelling/level.hpp).
add_library(tt_labelling_level INTERFACE)
target_include_directories(tt_labelling_level INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
add_library(tissuetrack::labelling_level ALIAS tt_labelling_level)

# Force estimate and four-level force labelling with a Gaussian mixture fitted by EM.
tt_add_library(labelling
  SOURCES src/features.cpp src/levels.cpp src/gmm.cpp src/label_model.cpp src/labeller.cpp src/trainer.cpp src/frames_csv.cpp src/fem_features.cpp
  PUBLIC_LIBS Eigen3::Eigen tissuetrack::config tissuetrack::fem)

tt_add_test(labelling_test
  SOURCES tests/features_test.cpp tests/gmm_test.cpp tests/labeller_test.cpp tests/label_model_test.cpp
          tests/trainer_test.cpp tests/frames_csv_test.cpp
  LIBS tissuetrack::labelling
  LABELS unit)

# Zero allocations on the online path, with rt's counting allocator (absent in sanitizer builds,
# which interpose the allocator themselves).
if(NOT SANITIZER)
  tt_add_test(labelling_alloc_test
    SOURCES tests/alloc_test.cpp
    LIBS tissuetrack::labelling tissuetrack::alloc_guard
    LABELS unit rt)
endif()

tt_add_test(labelling_fem_test
  SOURCES tests/fem_features_test.cpp
  LIBS tissuetrack::labelling
  LABELS unit)


tt_add_test(labelling_cli_test
  SOURCES tests/cli_test.cpp
  LIBS tissuetrack::labelling
  LABELS integration
  TIMEOUT 120)
if(TARGET labelling_cli_test)
  add_dependencies(labelling_cli_test tissuetrack)
  target_compile_definitions(labelling_cli_test PRIVATE TT_TISSUETRACK_EXE="$<TARGET_FILE:tissuetrack>")
endif()
