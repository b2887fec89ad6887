# libcamera camera driver (Debian's libcamera 0.0.x): one colour stream, depth from a paired source.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBCAMERA REQUIRED IMPORTED_TARGET libcamera)

tt_add_library(libcamera
  SOURCES src/mapping.cpp src/libcamera_source.cpp
  PUBLIC_LIBS tissuetrack::v4l2 tissuetrack::frame PkgConfig::LIBCAMERA)

tt_add_test(libcamera_test
  SOURCES tests/mapping_test.cpp
  LIBS tissuetrack::libcamera
  LABELS unit
  TIMEOUT 60)

tt_add_test(libcamera_live_test
  SOURCES tests/live_test.cpp
  LIBS tissuetrack::libcamera
  LABELS integration
  TIMEOUT 60)
