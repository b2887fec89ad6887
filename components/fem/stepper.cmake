# The stepper's tests, validation and benchmark (model preparation has its own prepare.cmake).
tt_add_test(fem_model_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tests/model_test.cpp
  LIBS tissuetrack::fem
  LABELS unit)
