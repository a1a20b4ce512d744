#include "divcam/board/board_files.hpp"

#include <yaml-cpp/yaml.h>

#include <cctype>
#include <cmath>
#include <string>

#include "divcam/core/error.hpp"

namespace divcam::board {
namespace {

// Re-throws validate()'s message with the file in front.
void validate_from(const BoardSpec& spec, const std::string& file) {
  try {
    validate(spec);
  } catch (const Error& e) {
    throw Error(file + ": " + e.what());
  }
}

bool has_suffix(std::string_view text, std::string_view suffix) {
  if (text.size() < suffix.size()) return false;
  const std::string_view tail = text.substr(text.size() - suffix.size());
  for (std::size_t i = 0; i < suffix.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(tail[i])) != suffix[i]) return false;
  }
  return true;
}

}  // namespace

BoardSpec board_from_toml(TomlTable& table) {
  BoardSpec spec;
  const auto style = table.choice("style", {"standard", "kalibr"});
  if (!style) table.fail("style", "missing (\"standard\" or \"kalibr\")");
  spec.style = *parse_board_style(*style);
  const auto count = [&](std::string_view key) {
    const auto value = table.integer_in(key, 1, 1000);
    if (!value) table.fail(key, "missing (a tag count)");
    return static_cast<int>(*value);
  };
  spec.rows = count("rows");
  spec.cols = count("cols");
  const auto size = table.number_in("tag_size", 1e-6, 10.0);
  if (!size) table.fail("tag_size", "missing (metres)");
  spec.tag_size = *size;
  const auto spacing = table.number_in("spacing", 1e-6, 100.0);
  if (!spacing) table.fail("spacing", "missing (gap / tag_size)");
  spec.spacing = *spacing;
  if (const auto family = table.choice("family", {"tag36h11", "tagStandard41h12"})) {
    spec.family = *parse_tag_family(*family);
  }
  if (const auto first = table.integer_in("first_id", 0, 1 << 20)) spec.first_id = static_cast<int>(*first);
  return spec;
}

BoardSpec read_board_toml(const std::filesystem::path& path) {
  if (!std::filesystem::is_regular_file(path)) throw Error(path.string() + ": no such board file");
  const toml::table document = TomlTable::parse_file(path.string());
  TomlTable root(document, path.string());
  BoardSpec spec;
  if (auto board = root.table("board")) {
    spec = board_from_toml(*board);
    board->reject_unknown_keys();
  } else {
    spec = board_from_toml(root);
    root.reject_unknown_keys();
  }
  validate_from(spec, path.string());
  return spec;
}

BoardSpec read_kalibr_target(const std::filesystem::path& path) {
  const std::string file = path.string();
  if (!std::filesystem::is_regular_file(path)) throw Error(file + ": no such Kalibr target file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::Exception& e) {
    throw Error(file + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  if (!root.IsMap()) throw Error(file + ": expected a Kalibr target (a YAML map with target_type)");
  const auto fail = [&](const std::string& key, const std::string& message) {
    const YAML::Node node = root[key];
    std::string where = file;
    if (node) where += ":" + std::to_string(node.Mark().line + 1);
    std::string text = where + ": key '" + key + "'";
    if (node && node.IsScalar()) text += " = " + node.Scalar();
    throw Error(text + ": " + message);
  };
  const auto scalar = [&](const std::string& key) -> YAML::Node {
    const YAML::Node node = root[key];
    if (!node) fail(key, "missing");
    if (!node.IsScalar()) fail(key, "expected a single value");
    return node;
  };
  const auto as_int = [&](const std::string& key, int lo, int hi) {
    int value = 0;
    if (!YAML::convert<int>::decode(scalar(key), value)) fail(key, "expected an integer");
    if (value < lo || value > hi) fail(key, "allowed: " + std::to_string(lo) + " to " + std::to_string(hi));
    return value;
  };
  const auto as_number = [&](const std::string& key) {
    double value = 0.0;
    if (!YAML::convert<double>::decode(scalar(key), value) || !std::isfinite(value) || !(value > 0.0)) {
      fail(key, "expected a positive number");
    }
    return value;
  };
  const std::string type = scalar("target_type").Scalar();
  if (type != "aprilgrid") {
    fail("target_type", "divcam calibrates from AprilTag boards: only 'aprilgrid' targets are supported");
  }
  BoardSpec spec;
  spec.style = BoardStyle::kalibr;
  spec.family = TagFamily::tag36h11;  // Kalibr's aprilgrid is always tag36h11
  spec.rows = as_int("tagRows", 1, 1000);
  spec.cols = as_int("tagCols", 1, 1000);
  spec.tag_size = as_number("tagSize");
  spec.spacing = as_number("tagSpacing");
  if (root["codeOffset"]) spec.first_id = as_int("codeOffset", 0, 1 << 20);
  validate_from(spec, file);
  return spec;
}

BoardSpec load_board(std::string_view spec_or_path) {
  const std::filesystem::path path{std::string(spec_or_path)};
  if (has_suffix(spec_or_path, ".yaml") || has_suffix(spec_or_path, ".yml")) return read_kalibr_target(path);
  if (has_suffix(spec_or_path, ".toml")) return read_board_toml(path);
  return parse_board_spec(spec_or_path);
}

}  // namespace divcam::board
