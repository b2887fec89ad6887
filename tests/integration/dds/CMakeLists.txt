# Two-process DDS tests: a stand-in node publishing through tissuetrack::publish and the real
# `tissuetrack console`, on loopback and on domains of their own.
if(NOT TT_BUILD_TESTS)
  return()  # the stand-in nodes exist only for these tests
endif()
add_executable(tt_dds_test_node test_node.cpp)
target_link_libraries(tt_dds_test_node PRIVATE tissuetrack::publish)
tt_apply_defaults(tt_dds_test_node)

# A node of another topic version (types compiled only for tests) for the refusal test.
tt_add_topics_library(tt_topics_v2_test ${CMAKE_CURRENT_SOURCE_DIR}/tissuetrack_topics_v2.idl)
add_executable(tt_dds_test_node_v2 test_node_v2.cpp)
target_link_libraries(tt_dds_test_node_v2 PRIVATE tt_topics_v2_test)
tt_apply_defaults(tt_dds_test_node_v2)

tt_add_test(dds_console_test SOURCES dds_console_test.cpp LIBS tissuetrack::config tissuetrack::json LABELS integration TIMEOUT 60)
target_compile_definitions(dds_console_test PRIVATE
  TT_TEST_NODE="$<TARGET_FILE:tt_dds_test_node>"
  TT_TEST_NODE_V2="$<TARGET_FILE:tt_dds_test_node_v2>"
  TT_CONSOLE_EXE="$<TARGET_FILE:tissuetrack>"
  TT_CYCLONE_XML="${TT_CONFIG_DIR}/cyclonedds.xml")
add_dependencies(dds_console_test tt_dds_test_node tt_dds_test_node_v2 tissuetrack)

# The console's window under Xvfb, checked on screenshots (xwd) and on its PNG frames.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
tt_add_test(console_window_test SOURCES console_window_test.cpp LIBS opencv_core opencv_imgproc opencv_imgcodecs
  LABELS integration TIMEOUT 120)
target_compile_definitions(console_window_test PRIVATE
  TT_TEST_NODE="$<TARGET_FILE:tt_dds_test_node>"
  TT_CONSOLE_EXE="$<TARGET_FILE:tissuetrack>"
  TT_CYCLONE_XML="${TT_CONFIG_DIR}/cyclonedds.xml")
add_dependencies(console_window_test tt_dds_test_node tissuetrack)

# DDS Security: a PKI made at test time (deploy/security/make-pki.sh), the secure profile of
# config/cyclonedds-security.xml, the stand-in node and the console with their identities.
tt_add_test(dds_security_test SOURCES dds_security_test.cpp LIBS tissuetrack::publish tissuetrack::json
  LABELS integration TIMEOUT 120)
target_compile_definitions(dds_security_test PRIVATE
  TT_TEST_NODE="$<TARGET_FILE:tt_dds_test_node>"
  TT_CONSOLE_EXE="$<TARGET_FILE:tissuetrack>"
  TT_CYCLONE_XML="${TT_CONFIG_DIR}/cyclonedds.xml"
  TT_SECURITY_PROFILE="${TT_CONFIG_DIR}/cyclonedds-security.xml"
  TT_MAKE_PKI="${PROJECT_SOURCE_DIR}/deploy/security/make-pki.sh")
add_dependencies(dds_security_test tt_dds_test_node tissuetrack)
