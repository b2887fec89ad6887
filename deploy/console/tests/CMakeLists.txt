# Console tests that need no window and no DDS: text fitting, layout, display rules, rendering.
tt_add_test(console_view_test
  SOURCES text_fit_test.cpp display_rules_test.cpp render_test.cpp
  LIBS tissuetrack::console opencv_imgproc
  LABELS unit)
