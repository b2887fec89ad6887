# Keypoint correspondences: depth -> model-frame cloud, keypoint selection, OBB tests on a PCL octree.
find_package(PCL 1.13 REQUIRED COMPONENTS common octree search)
tt_add_library(correspondence
  SOURCES src/box_search.cpp src/matcher.cpp src/tool_targets.cpp src/tool_registration.cpp
  PUBLIC_LIBS Eigen3::Eigen tissuetrack::frame tissuetrack::fem tissuetrack::config
  PRIVATE_LIBS ${PCL_LIBRARIES})
# PCL stays out of the public headers (pimpl); its headers are third-party, hence SYSTEM.
target_include_directories(tt_correspondence SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(tt_correspondence PRIVATE ${PCL_DEFINITIONS})

tt_add_test(correspondence_test
  SOURCES tests/box_search_test.cpp tests/matcher_test.cpp tests/tool_targets_test.cpp tests/tool_registration_test.cpp tests/synthetic_scene.cpp
  LIBS tissuetrack::correspondence
  LABELS unit)


# Zero allocations per frame with the grid index, with rt's counting allocator (absent in
# sanitizer builds, which interpose the allocator themselves).
if(NOT SANITIZER)
  tt_add_test(correspondence_alloc_test
    SOURCES tests/alloc_test.cpp tests/synthetic_scene.cpp
    LIBS tissuetrack::correspondence tissuetrack::alloc_guard
    LABELS unit rt)
endif()
