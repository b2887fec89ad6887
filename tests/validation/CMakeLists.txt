# Validation of the FEM stepper against analytic solutions and CalculiX (ccx, NLGEOM).
tt_add_test(fem_validation_test
  SOURCES fem_validation_test.cpp
  LIBS tissuetrack::fem tissuetrack::json
  LABELS validation
  TIMEOUT 600)
if(TARGET fem_validation_test)
  target_compile_definitions(fem_validation_test PRIVATE TT_EXE="$<TARGET_FILE:tissuetrack>")
  add_dependencies(fem_validation_test tissuetrack)
endif()
