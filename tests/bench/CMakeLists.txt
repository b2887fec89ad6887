# Benchmarks by area (tests/bench/<area>/); each subfolder with a CMakeLists.txt is picked up.
file(GLOB _tt_bench_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _tt_bench_dirs)
foreach(dir ${_tt_bench_dirs})
  if(EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
