# Integration tests, one folder per area. Each subfolder with a CMakeLists.txt is picked up.
file(GLOB _tt_test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _tt_test_dirs)
foreach(dir ${_tt_test_dirs})
  if(EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
