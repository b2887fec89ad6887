cmake_minimum_required(VERSION 3.25)
project(tissuetrack VERSION 0.1.0 DESCRIPTION "Real-time soft-tissue deformation and force tracking" LANGUAGES C CXX)

set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

set(SANITIZER "" CACHE STRING "Sanitizers for every target: empty, 'address;undefined' or 'thread'")
option(TT_BUILD_TESTS "Build the tests" ON)
option(TT_BUILD_BENCH "Build the benchmarks" ON)
option(TT_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)

set(TT_SANITIZER_FLAGS "")
if(SANITIZER)
  string(REPLACE ";" "," _tt_san "${SANITIZER}")
  # -O1, as the sanitizers' own documentation advises: address+undefined at -O2 took 35 min of
  # compiling on 2 cores (UBSan's checks on inlined Eigen code dominate), -O1 about a third less.
  set(TT_SANITIZER_FLAGS -O1 -fsanitize=${_tt_san} -fno-omit-frame-pointer -fno-sanitize-recover=all)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
if(TT_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  enable_testing()
endif()
find_package(benchmark REQUIRED)

# The one place where standard, warnings and sanitizers are applied; every target of ours goes through it.
function(tt_apply_defaults target)
  target_compile_features(${target} PRIVATE cxx_std_20)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Werror>
    # Release is -O2 (after CMake's -O3, so it wins), as Debian builds its packages and as every
    # figure in docs/ was measured (RelWithDebInfo). At -O3 GCC 12 inlines libstdc++ deeper and
    # reports false -Wrestrict and -Wstringop-overflow on correct string and vector code (GCC bugs
    # 105651, 106199), which -Werror turns into a failed build.
    $<$<CONFIG:Release>:-O2>
    ${TT_SANITIZER_FLAGS})
  target_link_options(${target} PRIVATE ${TT_SANITIZER_FLAGS})
endfunction()

# tt_add_library(NAME SOURCES ... [PUBLIC_LIBS ...] [PRIVATE_LIBS ...])
# Creates tt_<NAME> with alias tissuetrack::<NAME>, public headers in include/, and registers it
# so the tissuetrack executable links it.
function(tt_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  if(ARG_SOURCES)
    add_library(tt_${name} STATIC ${ARG_SOURCES})
    target_include_directories(tt_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
    target_link_libraries(tt_${name} PUBLIC ${ARG_PUBLIC_LIBS} PRIVATE ${ARG_PRIVATE_LIBS})
    tt_apply_defaults(tt_${name})
  else()
    add_library(tt_${name} INTERFACE)
    target_include_directories(tt_${name} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
    target_link_libraries(tt_${name} INTERFACE ${ARG_PUBLIC_LIBS})
    target_compile_features(tt_${name} INTERFACE cxx_std_20)
  endif()
  add_library(tissuetrack::${name} ALIAS tt_${name})
  set_property(GLOBAL APPEND PROPERTY TT_LIBRARIES tt_${name})
endfunction()

# tt_add_test(NAME SOURCES ... LABELS ... [LIBS ...] [TIMEOUT s])
# One gtest executable registered with ctest under the given labels.
function(tt_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LABELS;LIBS" ${ARGN})
  if(NOT TT_BUILD_TESTS)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main Threads::Threads)
  tt_apply_defaults(${name})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  gtest_discover_tests(${name}
    PROPERTIES TIMEOUT ${ARG_TIMEOUT}
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
    DISCOVERY_TIMEOUT 60
    TEST_LIST ${name}_TESTS)
  # Labels are set by a script that ctest reads after the discovered tests: gtest_discover_tests
  # would flatten a list of several labels ("unit;rt") into separate property arguments.
  set(_tt_labels_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  file(WRITE ${_tt_labels_file}
    "foreach(_t IN LISTS ${name}_TESTS)\n  set_tests_properties(\"\${_t}\" PROPERTIES LABELS \"${ARG_LABELS}\")\nendforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_tt_labels_file})
  foreach(label IN LISTS ARG_LABELS)
    set_property(GLOBAL APPEND PROPERTY TT_TEST_TARGETS_${label} ${name})
  endforeach()
endfunction()

# tt_add_bench(NAME SOURCES ... [LIBS ...]): a benchmark executable (prints figures, asserts nothing).
# With TT_BUILD_BENCH=OFF the target still exists (callers may add properties) but is not built by default.
function(tt_add_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} benchmark::benchmark Threads::Threads)
  tt_apply_defaults(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
  if(NOT TT_BUILD_BENCH)
    set_target_properties(${name} PROPERTIES EXCLUDE_FROM_ALL ON)
  endif()
endfunction()

set(TT_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(TT_CONFIG_DIR ${CMAKE_CURRENT_SOURCE_DIR}/config)

# Where the Debian package puts things (deploy/package, docs/deployment.md). An installed binary, which
# has no source tree beside it, finds its configuration in TT_INSTALL_CONFIG_DIR.
set(TT_INSTALL_PREFIX /usr)
set(TT_INSTALL_CONFIG_DIR /etc/tissuetrack)          # editable configuration, conffiles
set(TT_INSTALL_DATA_DIR /usr/share/tissuetrack)      # shipped phantoms, label models, scenes, cameras
set(TT_INSTALL_STATE_DIR /var/lib/tissuetrack)       # prepared models, demo recording, run outputs

# The floors, bottom up (docs/architecture.md): rt, base (configuration, frame types, topics), platform
# (cameras, recordings, the service manager), components (the algorithms), drivers (the simulator,
# offline evaluation, the source factory), deploy (the executables). A folder includes only from its
# own floor or below (tests/layering checks it). Every folder with a CMakeLists.txt is picked up, so a
# new component needs no edit here. Order does not matter: CMake resolves target names at generate time.
add_subdirectory(rt)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/idl/CMakeLists.txt)
  add_subdirectory(idl)
endif()
foreach(layer base platform components drivers)
  file(GLOB _tt_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*)
  list(SORT _tt_dirs)
  foreach(dir ${_tt_dirs})
    if(EXISTS ${dir}/CMakeLists.txt)
      add_subdirectory(${dir})
    endif()
  endforeach()
endforeach()
add_subdirectory(deploy)
add_subdirectory(tests)

# tests_<label>: builds just the test executables of one label (the sanitizer builds use these).
if(TT_BUILD_TESTS)
  foreach(label unit integration timing validation rt)
    get_property(_tt_label_targets GLOBAL PROPERTY TT_TEST_TARGETS_${label})
    add_custom_target(tests_${label})
    if(_tt_label_targets)
      add_dependencies(tests_${label} ${_tt_label_targets})
    endif()
  endforeach()
endif()
