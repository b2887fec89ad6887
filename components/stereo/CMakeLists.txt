# Stereo and temporal deformation recovery on a cubic B-spline lattice (seed 001, section II-A).
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc calib3d)
tt_add_library(stereo
  SOURCES src/bspline_lattice.cpp src/lm_solver.cpp src/pyramid.cpp src/warp_cost.cpp
          src/deformation_recovery.cpp src/triangulation.cpp src/rectifier.cpp src/tool_silhouette.cpp src/local_contrast.cpp
  PUBLIC_LIBS Eigen3::Eigen opencv_core tissuetrack::frame
  PRIVATE_LIBS opencv_imgproc opencv_calib3d tissuetrack::rt)
# The per-pixel loops and the band Cholesky vectorise at -O3 (12-20 % faster per pair, measured with
# stereo_bench); without -ffast-math the results are the same as at -O2.
target_compile_options(tt_stereo PRIVATE -O3)

# Label rt as well: the solve runs on an rt::ForkJoin team, so CI runs these under ThreadSanitizer.
tt_add_test(stereo_test
  SOURCES tests/bspline_test.cpp tests/cost_test.cpp tests/recovery_test.cpp tests/params_test.cpp
          tests/triangulation_test.cpp tests/rectifier_test.cpp tests/local_contrast_test.cpp tests/synthetic.cpp
  LIBS tissuetrack::stereo
  LABELS unit rt)

# Zero allocations in the per-frame solve, with rt's counting allocator (absent in sanitizer
# builds, which interpose the allocator themselves).
if(NOT SANITIZER)
  tt_add_test(stereo_alloc_test
    SOURCES tests/alloc_test.cpp tests/synthetic.cpp
    LIBS tissuetrack::stereo tissuetrack::alloc_guard
    LABELS unit rt)
endif()
