#include "tissuetrack/config/yaml_reader.hpp"

#include <gtest/gtest.h>

using tt::config::ConfigError;
using tt::config::load_text;

namespace {

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(YamlReader, ReadsValuesAndDefaults) {
  auto s = load_text("period_ns: 1000000\nname: kidney\nratio: 0.5\nflag: true\nv: [1, 2, 3]\n", "t.yaml");
  EXPECT_EQ(s.integer("period_ns", 0, "ns"), 1000000);
  EXPECT_EQ(s.text("name", ""), "kidney");
  EXPECT_DOUBLE_EQ(s.number("ratio", 0.0, ""), 0.5);
  EXPECT_TRUE(s.boolean("flag", false));
  EXPECT_EQ(s.numbers("v", {}, "m", 3), (std::vector<double>{1, 2, 3}));
  EXPECT_DOUBLE_EQ(s.number("absent", 7.5, "s"), 7.5);
  EXPECT_NO_THROW(s.finish());
}

TEST(YamlReader, UnknownKeyNamesFileLineAndKey) {
  auto s = load_text("good: 1\ntypo_key: 2\n", "tasks.yaml");
  s.integer("good", 0, "");
  const std::string msg = message_of([&] { s.finish(); });
  EXPECT_NE(msg.find("tasks.yaml:2"), std::string::npos) << msg;
  EXPECT_NE(msg.find("typo_key"), std::string::npos) << msg;
  EXPECT_NE(msg.find("unknown key"), std::string::npos) << msg;
}

TEST(YamlReader, WrongTypeSaysWhatWasExpected) {
  auto s = load_text("group:\n  period_ns: fast\n", "tasks.yaml");
  auto g = s.section("group");
  const std::string msg = message_of([&] { g.integer("period_ns", 0, "ns"); });
  EXPECT_NE(msg.find("group.period_ns"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected an integer in ns"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'fast'"), std::string::npos) << msg;
}

TEST(YamlReader, RangeAndChoiceAreChecked) {
  auto s = load_text("nu: 0.5\nmode: fastest\nE: -1\n", "materials.yaml");
  EXPECT_NE(message_of([&] { s.in_range("nu", 0.3, -1.0, 0.4999, ""); }).find("[-1, 0.4999]"), std::string::npos);
  EXPECT_NE(message_of([&] { s.choice("mode", "live", {"live", "fast"}); }).find("{live, fast}"), std::string::npos);
  EXPECT_NE(message_of([&] { s.positive("E", 1.0, "Pa"); }).find("positive number in Pa"), std::string::npos);
}

TEST(YamlReader, NestedUnknownKeysAreReportedWithTheirPath) {
  auto s = load_text("groups:\n  - name: a\n    rate: 3\n", "tasks.yaml");
  auto groups = s.sections("groups");
  ASSERT_EQ(groups.size(), 1u);
  groups[0].text("name", "");
  const std::string msg = message_of([&] { groups[0].finish(); });
  EXPECT_NE(msg.find("groups[0].rate"), std::string::npos) << msg;
}

TEST(YamlReader, MissingRequiredAndMalformedFiles) {
  auto s = load_text("a: 1\n", "x.yaml");
  EXPECT_NE(message_of([&] { s.required_text("name"); }).find("required but missing"), std::string::npos);
  EXPECT_NE(message_of([] { load_text("a: [1, 2\n", "bad.yaml"); }).find("bad.yaml"), std::string::npos);
  EXPECT_NE(message_of([] { tt::config::load_file("/nonexistent/dir/x.yaml"); }).find("cannot open"), std::string::npos);
  EXPECT_NE(message_of([] { load_text("- 1\n- 2\n", "list.yaml"); }).find("mapping at the top level"), std::string::npos);
  // A directory where a file is expected (`run --config DIR`) is named as such, not read as empty.
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  const std::string m = message_of([&] { tt::config::load_file(dir); });
  EXPECT_NE(m.find(dir.string()), std::string::npos) << m;
  EXPECT_NE(m.find("is a directory"), std::string::npos) << m;
}

TEST(YamlReader, NonFiniteNumbersAreRejected) {
  auto s = load_text("x: .nan\ny: .inf\n", "n.yaml");
  EXPECT_NE(message_of([&] { s.number("x", 0.0, "m"); }).find("finite"), std::string::npos);
  EXPECT_NE(message_of([&] { s.number("y", 0.0, "m"); }).find("finite"), std::string::npos);
}

// yaml-cpp keeps the first of two equal keys and drops the second without a word; a duplicate is an
// error naming the file, the line of the second and the key's path, at any depth.
TEST(YamlReader, DuplicateKeysAreErrorsNamingFileLineAndKey) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"a: 1\nb: 2\na: 3\n", "dup.yaml:3: key 'a': duplicate key (first given on line 1)"},
      {"top:\n  x: 1\n  y: 2\n  x: 5\n", "dup.yaml:4: key 'top.x': duplicate key (first given on line 2)"},
      {"list:\n  - {n: 1, n: 2}\n", "key 'list[0].n': duplicate key"},
  };
  for (const auto& [text, expect] : cases) {
    try {
      (void)load_text(text, "dup.yaml");
      ADD_FAILURE() << "accepted:\n" << text;
    } catch (const tt::config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW((void)load_text("a: 1\nb:\n  a: 2\n", "ok.yaml"));  // the same key in another mapping
}
