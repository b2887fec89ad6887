find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
tt_add_library(publish
  SOURCES src/dds.cpp src/config.cpp src/topic_qos.cpp src/publisher.cpp
  PUBLIC_LIBS tissuetrack::topics tissuetrack::config tissuetrack::labelling_level CycloneDDS::ddsc Threads::Threads
  PRIVATE_LIBS tissuetrack::rt opencv_core opencv_imgproc opencv_imgcodecs)

if(TT_BUILD_TESTS)
  add_subdirectory(tests)
endif()
