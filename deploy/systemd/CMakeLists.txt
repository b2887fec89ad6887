# tissuetrack-node.service as systemd reads it; installed by deploy/package.
if(TT_BUILD_TESTS)
  add_test(NAME systemd_unit_verify COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/verify-unit.sh $<TARGET_FILE:tissuetrack>)
  set_tests_properties(systemd_unit_verify PROPERTIES LABELS integration SKIP_RETURN_CODE 77 TIMEOUT 60)
endif()
