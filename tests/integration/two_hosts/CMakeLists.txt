# Node and console on two hosts: network namespaces joined by a veth pair, the OR Cyclone
# configurations of config/ (one case with DDS Security on, its PKI made by
# deploy/security/make-pki.sh), and Debian's ddsperf on the same link. Needs root (CAP_SYS_ADMIN);
# without it the tests say SKIPPED and why.
if(NOT TT_BUILD_TESTS)
  return()
endif()
find_program(TT_IP_EXE ip PATHS /usr/sbin /sbin)          # iproute2 (deploy/install-deps.sh)
find_program(TT_DDSPERF_EXE ddsperf)                      # cyclonedds-tools
foreach(_tool TT_IP_EXE TT_DDSPERF_EXE)
  if(NOT ${_tool})
    set(${_tool} "")  # the tests then fail and name the missing tool
  endif()
endforeach()
tt_add_test(two_hosts_test SOURCES two_hosts_test.cpp LIBS tissuetrack::json LABELS integration TIMEOUT 120)
target_include_directories(two_hosts_test PRIVATE ${TT_SOURCE_DIR}/tests/integration/dds)
target_compile_definitions(two_hosts_test PRIVATE
  TT_TEST_NODE="$<TARGET_FILE:tt_dds_test_node>"
  TT_CONSOLE_EXE="$<TARGET_FILE:tissuetrack>"
  TT_CONFIG_DIR="${TT_CONFIG_DIR}"
  TT_IP_EXE="${TT_IP_EXE}"
  TT_DDSPERF_EXE="${TT_DDSPERF_EXE}"
  TT_MAKE_PKI="${PROJECT_SOURCE_DIR}/deploy/security/make-pki.sh")
add_dependencies(two_hosts_test tt_dds_test_node tissuetrack)
