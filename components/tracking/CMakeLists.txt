# The per-frame tracker (pose -> correspondences -> FEM) shared by `tissuetrack track` and the node.
tt_add_library(tracking
  SOURCES src/tracker.cpp
  PUBLIC_LIBS tissuetrack::pose tissuetrack::correspondence tissuetrack::fem tissuetrack::frame)

tt_add_test(tracking_test
  SOURCES tests/tracker_test.cpp ../correspondence/tests/synthetic_scene.cpp
  LIBS tissuetrack::tracking
  LABELS unit)
