find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(OpenSSL REQUIRED)  # checks of the DDS Security files before Cyclone reads them
tt_add_library(publish
  SOURCES src/dds.cpp src/config.cpp src/topic_qos.cpp src/publisher.cpp src/security.cpp
  PUBLIC_LIBS tissuetrack::topics tissuetrack::config tissuetrack::labelling_level CycloneDDS::ddsc Threads::Threads
  PRIVATE_LIBS tissuetrack::rt opencv_core opencv_imgproc opencv_imgcodecs OpenSSL::Crypto)

if(TT_BUILD_TESTS)
  add_subdirectory(tests)
endif()
