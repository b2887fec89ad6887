# Model preparation: TetGen (library mode) for meshing, and the preparation tests.
target_link_libraries(tt_fem PRIVATE tet)
target_compile_definitions(tt_fem PRIVATE TETLIBRARY)

tt_add_test(fem_prepare_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tests/prepare_test.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/tests/surface_io_test.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/tests/model_file_test.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/tests/material_library_test.cpp
  LIBS tissuetrack::fem
  LABELS unit)
if(TT_BUILD_TESTS)
  target_compile_definitions(fem_prepare_test PRIVATE
    TT_TEST_CONFIG_DIR="${TT_CONFIG_DIR}"
    TT_TEST_PHANTOM_SCRIPT="${TT_SOURCE_DIR}/deploy/phantoms/make_phantoms.py")
endif()
