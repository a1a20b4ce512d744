#include "divcam/calib/calibration_file.hpp"

#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <toml++/toml.h>

#include "divcam/core/error.hpp"
#include "divcam/core/toml_reader.hpp"

namespace divcam::calib {
namespace {

constexpr std::string_view kFormat = "divcam-calibration";
constexpr std::int64_t kVersion = 1;
// Generous bounds that still catch garbage: |alpha| beyond a few would fold the image
// corners past C_alpha (Sec. 4.7); c is in half sensor diagonals.
constexpr double kMaxAbsAlpha = 10.0;
constexpr double kMaxC = 1000.0;
constexpr std::int64_t kMaxCount = std::int64_t{1} << 31;

template <class T>
T required(std::optional<T> value, const TomlTable& table, std::string_view key) {
  if (!value) table.fail(key, "missing (required)");
  return *value;
}

TomlTable section(TomlTable& root, std::string_view key) {
  return required(root.table(key), root, key);
}

}  // namespace

std::string_view name(LensModel model) {
  switch (model) {
    case LensModel::division: return "division";
    case LensModel::iterated2: return "iterated2";
  }
  return "unknown";
}

Calibration read_calibration(const std::filesystem::path& path) {
  if (!std::filesystem::is_regular_file(path)) {
    throw Error(path.string() + ": no such calibration file");
  }
  const toml::table document = TomlTable::parse_file(path.string());
  TomlTable root(document, path.string());
  required(root.choice("format", {std::string(kFormat)}), root, "format");
  required(root.integer_in("version", kVersion, kVersion), root, "version");

  Calibration c;
  TomlTable image = section(root, "image");
  c.width = static_cast<int>(required(image.integer_in("width", 1, 65535), image, "width"));
  c.height = static_cast<int>(required(image.integer_in("height", 1, 65535), image, "height"));

  TomlTable lens = section(root, "lens");
  const std::string model = required(
      lens.choice("model", {std::string(name(LensModel::division)),
                            std::string(name(LensModel::iterated2))}),
      lens, "model");
  c.model = model == name(LensModel::iterated2) ? LensModel::iterated2 : LensModel::division;
  const auto alpha_of = [&](std::string_view key) {
    return lens.number_in(key, -kMaxAbsAlpha, kMaxAbsAlpha);
  };
  c.alpha = required(alpha_of("alpha"), lens, "alpha");
  c.alpha_sigma = required(lens.number_in("alpha_sigma", 0.0, kMaxAbsAlpha), lens, "alpha_sigma");
  const auto alpha1 = alpha_of("alpha1");
  const auto alpha2 = alpha_of("alpha2");
  if (c.model == LensModel::iterated2) {
    c.alpha1 = required(alpha1, lens, "alpha1");
    c.alpha2 = required(alpha2, lens, "alpha2");
  }
  c.c = required(lens.number_in("c", 0.0, kMaxC), lens, "c");
  c.alpha_hat = required(lens.number_in("alpha_hat", -kMaxAbsAlpha * kMaxC * kMaxC,
                                        kMaxAbsAlpha * kMaxC * kMaxC),
                         lens, "alpha_hat");
  const std::vector<double> center = required(lens.numbers("center_px"), lens, "center_px");
  if (center.size() != 2) lens.fail("center_px", "expected two numbers [du, dv]");
  c.center_px = {center[0], center[1]};
  if (!(c.center_px.array().abs() <= Eigen::Array2d(c.width, c.height)).all()) {
    lens.fail("center_px", "the distortion center must lie within the image size");
  }
  lens.reject_unknown_keys();

  TomlTable fit = section(root, "fit");
  const auto count = [&](std::string_view key) {
    return static_cast<int>(required(fit.integer_in(key, 0, kMaxCount - 1), fit, key));
  };
  c.lines = count("lines");
  c.points = count("points");
  c.frames = count("frames");
  const double inf = std::numeric_limits<double>::max();
  c.rms_px = required(fit.number_in("rms_px", 0.0, inf), fit, "rms_px");
  c.p95_px = required(fit.number_in("p95_px", 0.0, inf), fit, "p95_px");
  c.coverage = required(fit.number_in("coverage", 0.0, 1.0), fit, "coverage");
  fit.reject_unknown_keys();

  if (auto source = root.table("source")) {
    c.board = source->string("board").value_or("");
    c.date = source->string("date").value_or("");
    c.tool_version = source->string("tool_version").value_or("");
    source->reject_unknown_keys();
  }
  image.reject_unknown_keys();
  root.reject_unknown_keys();
  return c;
}

std::string format_calibration(const Calibration& c) {
  toml::table lens{
      {"model", std::string(name(c.model))},
      {"alpha", c.alpha},
      {"alpha_sigma", c.alpha_sigma},
      {"c", c.c},
      {"alpha_hat", c.alpha_hat},
      {"center_px", toml::array{c.center_px.x(), c.center_px.y()}},
  };
  if (c.model == LensModel::iterated2) {
    lens.insert("alpha1", c.alpha1);
    lens.insert("alpha2", c.alpha2);
  }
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
