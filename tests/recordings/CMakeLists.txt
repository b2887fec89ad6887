# Shared simulated recordings, made once per build tree by the ctest fixture `sim_recordings`.
#
#   ${CMAKE_BINARY_DIR}/recordings/<name>     name            scene   seed  frames  stream
#                                             kidney          kidney  1     TT_SIM_FRAMES
#                                             sponge          sponge  1     TT_SIM_FRAMES
#                                             brain           brain   1     TT_SIM_FRAMES
#                                             kidney_heldout  kidney  2     TT_SIM_FRAMES
#                                             sponge_heldout  sponge  2     TT_SIM_FRAMES
#                                             brain_heldout   brain   2     TT_SIM_FRAMES
#
# 30 fps, 640x480, with truth/ (docs/recording-format.md). Seed 2 gives other sensor noise AND
# other presses (positions, depths, speeds: the scenes' press_jitter), so the held-out recordings
# are not the training ones. Timing tests that need a longer stream loop a recording (replay loop).
#
# Use: set_tests_properties(<t> PROPERTIES FIXTURES_REQUIRED sim_recordings
#        ENVIRONMENT TT_SIM_RECORDINGS=${TT_SIM_RECORDINGS_DIR})
# A recording the simulator had to stop early (its truth FEM became invalid under a press) is kept
# when it has at least half the frames; the fixture's output then says WARNING with the reason.
# A recording whose stamp (scene, config, seed, frames, simulator/recorder/FEM sources, version) is
# unchanged is not recorded again.
set(TT_SIM_FRAMES 90 CACHE STRING "frames per shared simulated recording (30 fps)")
set(TT_SIM_RECORDINGS_DIR ${CMAKE_BINARY_DIR}/recordings CACHE INTERNAL "shared simulated recordings")

if(NOT TT_BUILD_TESTS OR NOT TARGET tissuetrack)
  return()
endif()
set(_tt_specs)
foreach(scene kidney sponge brain)
  list(APPEND _tt_specs ${scene}:${scene}:1:${TT_SIM_FRAMES} ${scene}_heldout:${scene}:2:${TT_SIM_FRAMES})
endforeach()
add_test(NAME sim_recordings
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/record_sim.sh $<TARGET_FILE:tissuetrack> ${TT_SOURCE_DIR}
          ${TT_SIM_RECORDINGS_DIR} ${_tt_specs})
set_tests_properties(sim_recordings PROPERTIES
  FIXTURES_SETUP sim_recordings
  LABELS "integration;fixture"
  TIMEOUT 900)
