# Stereo deformation recovery per 640x480 pair against OpenCV's StereoSGBM on the same pairs, and the
# seed's Table I analogue (energy and det J range with the penalty off, phi = 0 and phi = 0.07).
find_package(OpenCV 4.6 REQUIRED COMPONENTS core calib3d)
tt_add_bench(stereo_bench
  SOURCES stereo_bench.cpp ${TT_SOURCE_DIR}/components/stereo/tests/synthetic.cpp
  LIBS tissuetrack::stereo tissuetrack::replay tissuetrack::sources tissuetrack::rt opencv_calib3d)
