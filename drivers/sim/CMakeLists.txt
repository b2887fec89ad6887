# The simulated RGB-D camera with FEM ground truth ("sim:SCENE").
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc aruco)
tt_add_library(sim
  SOURCES src/depth_noise.cpp src/rasteriser.cpp src/scene.cpp src/tool_motion.cpp src/tool_contact.cpp src/sim_source.cpp
          src/simulated_camera.cpp src/stereo_sim_source.cpp
  PUBLIC_LIBS tissuetrack::frame tissuetrack::recording tissuetrack::rt tissuetrack::pose
              tissuetrack::fem Eigen3::Eigen opencv_core
  PRIVATE_LIBS tissuetrack::config opencv_imgproc)

tt_add_test(sim_unit_test
  SOURCES tests/depth_noise_test.cpp tests/rasteriser_test.cpp tests/scene_test.cpp tests/tool_contact_test.cpp
          tests/stereo_texture_test.cpp
  LIBS tissuetrack::sim
  LABELS unit)
if(TARGET sim_unit_test)
  target_compile_definitions(sim_unit_test PRIVATE TT_TEST_CONFIG_DIR="${TT_CONFIG_DIR}")
endif()

# Meshes the phantom twice per source (TetGen, seconds): integration, not unit.
tt_add_test(sim_test
  SOURCES tests/sim_test.cpp
  LIBS tissuetrack::sim tissuetrack::recorder tissuetrack::replay tissuetrack::recording
  LABELS integration
  TIMEOUT 300)
if(TARGET sim_test)
  target_compile_definitions(sim_test PRIVATE TT_TEST_CONFIG_DIR="${TT_CONFIG_DIR}")
endif()

# The stereo endoscope on the kidney scene (meshes it once, tens of frames of FEM): integration.
# It counts allocations with rt's counting allocator, which sanitizer builds do not have (they
# interpose the allocator themselves).
if(NOT SANITIZER)
  tt_add_test(stereo_sim_test
    SOURCES tests/stereo_sim_test.cpp
    LIBS tissuetrack::sim tissuetrack::stereo tissuetrack::alloc_guard
    LABELS integration
    TIMEOUT 600)
  if(TARGET stereo_sim_test)
    target_compile_definitions(stereo_sim_test PRIVATE TT_TEST_CONFIG_DIR="${TT_CONFIG_DIR}")
  endif()
endif()
