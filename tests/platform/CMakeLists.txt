# End-to-end tests of the recording tools through the tissuetrack executable.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
tt_add_test(record_cli_test
  SOURCES record_cli_test.cpp
  LIBS tissuetrack::replay tissuetrack::recording opencv_core opencv_imgcodecs
  LABELS integration)
if(TARGET record_cli_test)
  target_include_directories(record_cli_test PRIVATE ${TT_SOURCE_DIR}/platform/replay/tests)
  target_compile_definitions(record_cli_test PRIVATE TT_EXE="$<TARGET_FILE:tissuetrack>")
  add_dependencies(record_cli_test tissuetrack)
endif()
