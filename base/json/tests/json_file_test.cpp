#include "tissuetrack/json/json_file.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

namespace tt::json {
namespace {

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("tt_json_" + std::to_string(::getpid()) + "_" + name);
}

TEST(JsonFile, WritesAndReadsBackWithKeysInOrderAndEscapes) {
  Json j;
  j["zeta"] = 1;
  j["alpha"] = "quote \" backslash \\ newline \n tab \t bell \a";
  j["list"] = {1.5, 2, "x"};
  const auto file = temp_file("roundtrip.json");
  write_file(file, j);
  const Json back = read_file(file);
  EXPECT_EQ(back, j);
  EXPECT_EQ(back.begin().key(), "zeta");  // written order kept
  EXPECT_FALSE(std::filesystem::exists(file.string() + ".partial"));
  std::filesystem::remove(file);
}

TEST(JsonFile, ControlCharactersAreEscapedNotDropped) {
  const std::string text = to_text(Json{{"reason", std::string("a\x01" "b")}});
  EXPECT_NE(text.find("a\\u0001b"), std::string::npos) << text;
}

TEST(JsonFile, NonFiniteNumbersBecomeNull) {
  const Json back = Json::parse(to_text(Json{{"x", std::numeric_limits<double>::quiet_NaN()}}));
  EXPECT_TRUE(back["x"].is_null());
}

TEST(JsonFile, ReadingTextThatIsNotJsonNamesTheFile) {
  const auto file = temp_file("broken.json");
  std::ofstream(file) << "{\"a\": 1,";
  try {
    (void)read_file(file);
    ADD_FAILURE() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not JSON"), std::string::npos) << e.what();
  }
  std::filesystem::remove(file);
  EXPECT_THROW((void)read_file(file), std::runtime_error);  // missing
}

TEST(JsonFile, AFileThatCannotBeWrittenIsAnErrorNamingIt) {
  const std::filesystem::path file = "/nonexistent-dir/report.json";
  try {
    write_file(file, Json::object());
    ADD_FAILURE() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tt::json
