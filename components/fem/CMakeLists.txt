# The FEM component: model preparation and the TLED Saint-Venant-Kirchhoff stepper.
# Sources in src/ are globbed; each *.cmake beside this file (prepare.cmake, stepper.cmake) adds its own
# tests and link needs.
file(GLOB _tt_fem_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
tt_add_library(fem
  SOURCES ${_tt_fem_sources}
  PUBLIC_LIBS Eigen3::Eigen tissuetrack::config)

file(GLOB _tt_fem_parts ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
list(SORT _tt_fem_parts)
foreach(part ${_tt_fem_parts})
  include(${part})
endforeach()
