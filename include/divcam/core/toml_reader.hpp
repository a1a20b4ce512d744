// Strict reading of TOML tables (config and calibration files): every error names the
// file, the line, the key, the value found and what is allowed, and keys nobody asked
// for are errors (a typo must not silently fall back to a default).
#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

namespace divcam {

class TomlTable {
 public:
  // Parses a file; syntax errors throw divcam::Error "FILE:LINE:COL: ...".
  static toml::table parse_file(const std::string& path);

  TomlTable(const toml::table& table, std::string file, std::string path = "");

  bool has(std::string_view key) const;
  std::optional<TomlTable> table(std::string_view key);

  std::optional<std::string> string(std::string_view key);
  std::optional<double> number(std::string_view key);
  std::optional<std::int64_t> integer(std::string_view key);
  std::optional<bool> boolean(std::string_view key);
  std::optional<std::vector<double>> numbers(std::string_view key);

  // Range- and choice-checked forms.
  std::optional<double> number_in(std::string_view key, double lo, double hi);
  std::optional<std::int64_t> integer_in(std::string_view key, std::int64_t lo, std::int64_t hi);
  std::optional<std::string> choice(std::string_view key, const std::vector<std::string>& allowed);

  // Throws for every key of this table that was never read.
  void reject_unknown_keys() const;

  // "FILE:LINE: key 'section.key' = VALUE: MESSAGE"
  [[noreturn]] void fail(std::string_view key, const std::string& message) const;

 private:
  const toml::node* node(std::string_view key);
  std::string where(const toml::node* node) const;
  std::string dotted(std::string_view key) const;

  const toml::table* table_;
  std::string file_;
  std::string path_;
  std::set<std::string, std::less<>> read_;
};

}  // namespace divcam
