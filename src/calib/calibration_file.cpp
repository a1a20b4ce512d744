#include "divcam/calib/calibration_file.hpp"

#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>
#include <toml++/toml.h>

#include "divcam/core/error.hpp"

namespace divcam::calib {
namespace {

constexpr std::string_view kFormat = "divcam-calibration";
constexpr std::int64_t kVersion = 1;

// Reads typed values out of the parsed file, naming file, key and value on failure.
class Reader {
 public:
  Reader(const toml::table& root, std::string_view source) : root_(root), source_(source) {}

  [[noreturn]] void fail(std::string_view key, const std::string& what) const {
    throw Error(std::string(source_) + ": key '" + std::string(key) + "': " + what);
  }

  const toml::node* find(std::string_view key) const { return root_.at_path(key).node(); }

  static std::string describe(const toml::node& node) {
    std::ostringstream text;
    if (node.is_string()) {
      text << '"' << node.as_string()->get() << '"';
    } else if (node.is_table()) {
      text << "a table";
    } else if (node.is_array()) {
      text << "an array";
    } else {
      node.visit([&](const auto& value) { text << value; });
    }
    return text.str();
  }

  double number(std::string_view key, bool required = true, double fallback = 0.0) const {
    const toml::node* node = find(key);
    if (!node) {
      if (required) fail(key, "missing (a number is required)");
      return fallback;
    }
    const std::optional<double> value = node->value<double>();  // integers convert too
    if (!value || node->is_boolean() || node->is_string()) {
      fail(key, "expected a number, got " + describe(*node));
    }
    if (!std::isfinite(*value)) fail(key, "expected a finite number, got " + describe(*node));
    return *value;
  }

  std::int64_t integer(std::string_view key, std::int64_t min, std::int64_t max) const {
    const toml::node* node = find(key);
    if (!node) fail(key, "missing (an integer is required)");
    const auto* value = node->as_integer();
    if (!value) fail(key, "expected an integer, got " + describe(*node));
    if (value->get() < min || value->get() > max) {
      fail(key, "expected an integer in [" + std::to_string(min) + ", " + std::to_string(max) +
                    "], got " + describe(*node));
    }
    return value->get();
  }

  std::string string(std::string_view key, bool required = true) const {
    const toml::node* node = find(key);
    if (!node) {
      if (required) fail(key, "missing (a string is required)");
      return {};
    }
    const auto* value = node->as_string();
    if (!value) fail(key, "expected a string, got " + describe(*node));
    return value->get();
  }

  model::Vec2 vec2(std::string_view key) const {
    const toml::node* node = find(key);
    if (!node) fail(key, "missing (an array of two numbers is required)");
    const auto* array = node->as_array();
    if (!array || array->size() != 2 || !(*array)[0].value<double>() ||
        !(*array)[1].value<double>() || (*array)[0].is_boolean() || (*array)[1].is_boolean()) {
      fail(key, "expected an array of two numbers [du, dv], got " + describe(*node));
    }
    const model::Vec2 v(*(*array)[0].value<double>(), *(*array)[1].value<double>());
    if (!v.allFinite()) fail(key, "expected finite numbers, got " + describe(*node));
    return v;
  }

 private:
  const toml::table& root_;
  std::string_view source_;
};

double at_least(const Reader& in, std::string_view key, double min, bool required = true) {
  const double value = in.number(key, required);
  if (value < min) {
    in.fail(key, "expected a number >= " + std::to_string(min) + ", got " + std::to_string(value));
  }
  return value;
}

}  // namespace

std::string_view name(LensModel model) {
  switch (model) {
    case LensModel::division: return "division";
    case LensModel::iterated2: return "iterated2";
  }
  return "unknown";
}

Calibration parse_calibration(std::string_view toml_text, std::string_view source_name) {
  toml::table root;
  try {
    root = toml::parse(toml_text, source_name);
  } catch (const toml::parse_error& e) {
    std::ostringstream text;
    text << source_name << ':' << e.source().begin.line << ':' << e.source().begin.column
         << ": not valid TOML: " << e.description();
    throw Error(text.str());
  }
  const Reader in(root, source_name);

  if (const std::string format = in.string("format"); format != kFormat) {
    in.fail("format", "expected \"" + std::string(kFormat) + "\", got \"" + format + "\"");
  }
  in.integer("version", kVersion, kVersion);

  Calibration c;
  c.width = static_cast<int>(in.integer("image.width", 1, 65535));
  c.height = static_cast<int>(in.integer("image.height", 1, 65535));

  const std::string model = in.string("lens.model");
  if (model == name(LensModel::division)) {
    c.model = LensModel::division;
  } else if (model == name(LensModel::iterated2)) {
    c.model = LensModel::iterated2;
  } else {
    in.fail("lens.model", "expected \"division\" or \"iterated2\", got \"" + model + "\"");
  }
  c.alpha = in.number("lens.alpha");
  c.alpha_sigma = at_least(in, "lens.alpha_sigma", 0.0);
  const bool iterated = c.model == LensModel::iterated2;
  c.alpha1 = in.number("lens.alpha1", iterated);
  c.alpha2 = in.number("lens.alpha2", iterated);
  c.c = at_least(in, "lens.c", 0.0);
  c.alpha_hat = in.number("lens.alpha_hat");
  c.center_px = in.vec2("lens.center_px");

  c.lines = static_cast<int>(in.integer("fit.lines", 0, 1 << 30));
  c.points = static_cast<int>(in.integer("fit.points", 0, 1 << 30));
  c.frames = static_cast<int>(in.integer("fit.frames", 0, 1 << 30));
  c.rms_px = at_least(in, "fit.rms_px", 0.0);
  c.p95_px = at_least(in, "fit.p95_px", 0.0);
  c.coverage = at_least(in, "fit.coverage", 0.0);
  if (c.coverage > 1.0) in.fail("fit.coverage", "expected a fraction in [0, 1], got " + std::to_string(c.coverage));

  c.board = in.string("source.board", false);
  c.date = in.string("source.date", false);
  c.tool_version = in.string("source.tool_version", false);
  return c;
}

Calibration read_calibration(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw Error(path.string() + ": cannot open calibration file");
  std::ostringstream text;
  text << file.rdbuf();
  if (file.bad()) throw Error(path.string() + ": cannot read calibration file");
  return parse_calibration(text.str(), path.string());
}

std::string format_calibration(const Calibration& c) {
  const toml::table lens{
      {"model", std::string(name(c.model))},
      {"alpha", c.alpha},
      {"alpha_sigma", c.alpha_sigma},
      {"alpha1", c.alpha1},
      {"alpha2", c.alpha2},
      {"c", c.c},
      {"alpha_hat", c.alpha_hat},
      {"center_px", toml::array{c.center_px.x(), c.center_px.y()}},
  };
  const toml::table fit{
      {"lines", c.lines},   {"points", c.points}, {"frames", c.frames},
      {"rms_px", c.rms_px}, {"p95_px", c.p95_px}, {"coverage", c.coverage},
  };
  const toml::table source{
      {"board", c.board}, {"date", c.date}, {"tool_version", c.tool_version}};
  const toml::table root{
      {"format", std::string(kFormat)},
      {"version", kVersion},
      {"image", toml::table{{"width", c.width}, {"height", c.height}}},
      {"lens", lens},
      {"fit", fit},
      {"source", source},
  };
  std::ostringstream text;
  text << "# divcam calibration: the division model (Eq. 3) in the coordinates of Eq. 1\n"
       << root << '\n';
  return text.str();
}

void write_calibration(const Calibration& calibration, const std::filesystem::path& path) {
  const std::string text = format_calibration(calibration);
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) throw Error(path.string() + ": cannot create calibration file");
  file << text;
  file.close();
  if (!file) throw Error(path.string() + ": cannot write calibration file");
}

}  // namespace divcam::calib
