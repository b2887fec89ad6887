file(GLOB _tt_cmd_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(tissuetrack ${_tt_cmd_sources})
get_property(_tt_libs GLOBAL PROPERTY TT_LIBRARIES)
target_link_libraries(tissuetrack PRIVATE ${_tt_libs} CLI11::CLI11 Threads::Threads)
target_compile_definitions(tissuetrack PRIVATE TT_VERSION="${PROJECT_VERSION}")
tt_apply_defaults(tissuetrack)
set_target_properties(tissuetrack PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS tissuetrack RUNTIME DESTINATION bin)
# The rest of what ships: deploy/package.
