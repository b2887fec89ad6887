# The edge node's composition root: the pipeline on the rt scheduler, report, overlays and plot.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
tt_add_library(edge_node
  SOURCES src/capture_stage.cpp src/vision_stage.cpp src/fem_stage.cpp src/labelling_stage.cpp src/health_stage.cpp
          src/model_cache.cpp src/health_rule.cpp src/node_config.cpp src/node.cpp src/observer.cpp src/report.cpp
  PUBLIC_LIBS tissuetrack::config tissuetrack::labelling tissuetrack::frame tissuetrack::rt tissuetrack::publish
  PRIVATE_LIBS tissuetrack::rt tissuetrack::fem tissuetrack::pose tissuetrack::correspondence tissuetrack::tracking
               tissuetrack::json tissuetrack::service tissuetrack::sources tissuetrack::replay tissuetrack::recording
               opencv_core opencv_imgproc opencv_imgcodecs)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()


