#include "divcam/core/toml_reader.hpp"

#include <sstream>

#include "divcam/core/error.hpp"

namespace divcam {
namespace {

std::string describe(const toml::node& node) {
  std::ostringstream out;
  node.visit([&](const auto& value) { out << value; });
  return out.str();
}

}  // namespace

toml::table TomlTable::parse_file(const std::string& path) {
  try {
    return toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    const auto& begin = e.source().begin;
    throw Error(path + ":" + std::to_string(begin.line) + ":" + std::to_string(begin.column) +
                ": " + std::string(e.description()));
  }
}

TomlTable::TomlTable(const toml::table& table, std::string file, std::string path)
    : table_(&table), file_(std::move(file)), path_(std::move(path)) {}

bool TomlTable::has(std::string_view key) const { return table_->contains(key); }

const toml::node* TomlTable::node(std::string_view key) {
  read_.emplace(key);
  return table_->get(key);
}

std::string TomlTable::dotted(std::string_view key) const {
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

std::string TomlTable::where(const toml::node* n) const {
  const auto line = n ? n->source().begin.line : table_->source().begin.line;
  return file_ + ":" + std::to_string(line);
}

void TomlTable::fail(std::string_view key, const std::string& message) const {
  const toml::node* n = table_->get(key);
  std::string text = where(n) + ": key '" + dotted(key) + "'";
  if (n) text += " = " + describe(*n);
  throw Error(text + ": " + message);
}

std::optional<TomlTable> TomlTable::table(std::string_view key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const toml::table* t = n->as_table();
  if (!t) fail(key, "expected a table ([" + dotted(key) + "])");
  return TomlTable(*t, file_, dotted(key));
}

std::optional<std::string> TomlTable::string(std::string_view key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  if (!n->is_string()) fail(key, "expected a string");
  return n->as_string()->get();
}

std::optional<double> TomlTable::number(std::string_view key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  if (const auto* f = n->as_floating_point()) return f->get();
  if (const auto* i = n->as_integer()) return static_cast<double>(i->get());
  fail(key, "expected a number");
}

std::optional<std::int64_t> TomlTable::integer(std::string_view key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  if (const auto* i = n->as_integer()) return i->get();
  fail(key, "expected an integer");
}

std::optional<bool> TomlTable::boolean(std::string_view key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  if (const auto* b = n->as_boolean()) return b->get();
  fail(key, "expected true or false");
}

std::optional<std::vector<double>> TomlTable::numbers(std::string_view key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const toml::array* a = n->as_array();
  if (!a) fail(key, "expected an array of numbers");
  std::vector<double> values;
  for (const auto& element : *a) {
    if (const auto* f = element.as_floating_point()) {
      values.push_back(f->get());
    } else if (const auto* i = element.as_integer()) {
      values.push_back(static_cast<double>(i->get()));
    } else {
      fail(key, "expected an array of numbers");
    }
  }
  return values;
}

std::optional<double> TomlTable::number_in(std::string_view key, double lo, double hi) {
  const auto value = number(key);
  if (value && !(*value >= lo && *value <= hi)) {
    std::ostringstream allowed;
    allowed << "allowed: " << lo << " to " << hi;
    fail(key, allowed.str());
  }
  return value;
}

std::optional<std::int64_t> TomlTable::integer_in(std::string_view key, std::int64_t lo,
                                                  std::int64_t hi) {
  const auto value = integer(key);
  if (value && (*value < lo || *value > hi))
    fail(key, "allowed: " + std::to_string(lo) + " to " + std::to_string(hi));
  return value;
}

std::optional<std::string> TomlTable::choice(std::string_view key,
                                             const std::vector<std::string>& allowed) {
  const auto value = string(key);
  if (!value) return value;
  for (const auto& a : allowed)
    if (a == *value) return value;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  fail(key, "allowed: " + list);
}

void TomlTable::reject_unknown_keys() const {
  for (const auto& [key, value] : *table_) {
    if (read_.find(key.str()) != read_.end()) continue;
    throw Error(where(&value) + ": unknown key '" + dotted(key.str()) + "'");
  }
}

}  // namespace divcam
