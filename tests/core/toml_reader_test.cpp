// TomlTable: strict config reading with file:line in every error.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <fstream>

#include "divcam/core/error.hpp"
#include "divcam/core/toml_reader.hpp"

namespace divcam {
namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path.string();
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(TomlTable, ReadsTypedValuesAndNestedTables) {
  const auto path = write_temp("divcam_toml_ok.toml",
                               "[rails]\ngauge_m = 1.5\nenabled = true\nslots = 4\nname = \"x\"\n");
  const auto doc = TomlTable::parse_file(path);
  TomlTable root(doc, path);
  auto rails = root.table("rails");
  ASSERT_TRUE(rails);
  EXPECT_DOUBLE_EQ(*rails->number_in("gauge_m", 0.5, 3.0), 1.5);
  EXPECT_TRUE(*rails->boolean("enabled"));
  EXPECT_EQ(*rails->integer("slots"), 4);
  EXPECT_EQ(*rails->string("name"), "x");
  EXPECT_FALSE(rails->number("missing").has_value());
  EXPECT_NO_THROW(rails->reject_unknown_keys());
  EXPECT_NO_THROW(root.reject_unknown_keys());
}

TEST(TomlTable, ErrorsNameFileLineKeyValueAndAllowedRange) {
  const auto path = write_temp("divcam_toml_range.toml", "[rails]\n\ngauge_m = 9.0\n");
  const auto doc = TomlTable::parse_file(path);
  TomlTable root(doc, path);
  auto rails = root.table("rails");
  const auto message = error_of([&] { rails->number_in("gauge_m", 0.5, 3.0); });
  EXPECT_NE(message.find(path + ":3"), std::string::npos) << message;
  EXPECT_NE(message.find("rails.gauge_m"), std::string::npos) << message;
  EXPECT_NE(message.find("9.0"), std::string::npos) << message;
  EXPECT_NE(message.find("0.5 to 3"), std::string::npos) << message;
}

TEST(TomlTable, UnknownKeysAreErrors) {
  const auto path = write_temp("divcam_toml_unknown.toml", "[rails]\ngauge_m = 1.5\ngauge = 1\n");
  const auto doc = TomlTable::parse_file(path);
  TomlTable root(doc, path);
  auto rails = root.table("rails");
  rails->number("gauge_m");
  const auto message = error_of([&] { rails->reject_unknown_keys(); });
  EXPECT_NE(message.find("unknown key 'rails.gauge'"), std::string::npos) << message;
  EXPECT_NE(message.find(":3"), std::string::npos) << message;
}

TEST(TomlTable, WrongTypesAndChoicesAreNamed) {
  const auto path = write_temp("divcam_toml_types.toml", "a = \"text\"\npolicy = \"wide\"\n");
  const auto doc = TomlTable::parse_file(path);
  TomlTable root(doc, path);
  EXPECT_NE(error_of([&] { root.number("a"); }).find("expected a number"), std::string::npos);
  const auto message = error_of([&] { root.choice("policy", {"center", "fit", "crop"}); });
  EXPECT_NE(message.find("allowed: center, fit, crop"), std::string::npos) << message;
}

TEST(TomlTable, SyntaxErrorsCarryTheLine) {
  const auto path = write_temp("divcam_toml_syntax.toml", "a = 1\nb = = 2\n");
  const auto message = error_of([&] { TomlTable::parse_file(path); });
  EXPECT_NE(message.find(path + ":2:"), std::string::npos) << message;
}

}  // namespace
}  // namespace divcam
