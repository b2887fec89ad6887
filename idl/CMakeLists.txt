# DDS topic types: the IDL compiled by Cyclone's idlc into one static library, tissuetrack::topics.
# GLOBAL: the imported CycloneDDS::ddsc target is used by components and tests too.
find_package(CycloneDDS REQUIRED GLOBAL)

# tt_add_topics_library(<target> <idl file>): runs idlc (C backend) on one IDL file and compiles the
# generated code into a static library. The generated code is not ours, so it is built without our
# warning flags (-w) and its headers are system includes; sanitizer flags still apply.
function(tt_add_topics_library target idl)
  get_filename_component(_stem ${idl} NAME_WE)
  idlc_generate(TARGET ${target}_idl FILES ${idl} DEFAULT_EXTENSIBILITY final)
  add_library(${target} STATIC ${CMAKE_CURRENT_BINARY_DIR}/${_stem}.c)
  add_dependencies(${target} ${target}_idl_generate)
  target_include_directories(${target} SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
  target_link_libraries(${target} PUBLIC CycloneDDS::ddsc)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_options(${target} PRIVATE -w ${TT_SANITIZER_FLAGS})
endfunction()

tt_add_topics_library(tt_topics ${CMAKE_CURRENT_SOURCE_DIR}/tissuetrack_topics.idl)
target_include_directories(tt_topics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(tt_topics PUBLIC cxx_std_20)
add_library(tissuetrack::topics ALIAS tt_topics)
