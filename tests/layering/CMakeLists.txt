# The floors of docs/architecture.md, checked over every #include and link in the tree; and the
# checker itself on a small tree with one break of each kind, so that it cannot pass by seeing nothing.
if(TT_BUILD_TESTS)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  add_test(NAME layering_floors
    COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py ${TT_SOURCE_DIR})
  add_test(NAME layering_checker_catches_breaks
    COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py --self-test)
  set_tests_properties(layering_floors layering_checker_catches_breaks PROPERTIES LABELS unit TIMEOUT 60)
endif()
