# The stereo pipeline through the CLI: `record --source sim-stereo:kidney`, then `stereo-track` on
# it; checks the outputs, the error against truth and the refusal of a recording without stereo.yaml.
# Then the stereo depth through the FEM tracker: the node (--fast) and `track` on the same recording.
if(NOT TT_BUILD_TESTS OR NOT TARGET tissuetrack)
  return()
endif()
add_test(NAME stereo_track_cli
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/stereo_track_cli.sh $<TARGET_FILE:tissuetrack> ${CMAKE_CURRENT_BINARY_DIR}/work ${PROJECT_SOURCE_DIR}/config)
set_tests_properties(stereo_track_cli PROPERTIES LABELS "integration" TIMEOUT 900)
