# Reports as JSON: nlohmann::json (Debian's nlohmann-json3-dev) for every report the product writes
# and every test that reads one, and one atomic writer (a full disk never leaves half a report).
find_package(nlohmann_json 3 REQUIRED)
tt_add_library(json
  SOURCES src/json_file.cpp
  PUBLIC_LIBS nlohmann_json::nlohmann_json)

tt_add_test(json_test SOURCES tests/json_file_test.cpp LIBS tissuetrack::json LABELS unit)
