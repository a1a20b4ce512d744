// The calibration file: every field survives a write/read round trip exactly, and every
// kind of bad input is refused with a message naming the file, the key and the value.
#include "divcam/calib/calibration_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "divcam/core/error.hpp"

namespace divcam::calib {
namespace {

Calibration random_calibration(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Calibration c;
  c.model = rng() % 2 ? LensModel::division : LensModel::iterated2;
  c.alpha = 0.4 * u(rng);
  c.alpha_sigma = 1e-4 * (1.0 + u(rng));
  c.alpha1 = 0.3 * u(rng);
  c.alpha2 = 0.1 * u(rng);
  c.c = 1.0 + 0.5 * (1.0 + u(rng));
  c.alpha_hat = c.alpha * c.c * c.c;
  c.center_px = {5.0 * u(rng), 5.0 * u(rng)};
  c.width = 320 + static_cast<int>(rng() % 4000);
  c.height = 240 + static_cast<int>(rng() % 3000);
  c.lines = static_cast<int>(rng() % 100);
  c.points = static_cast<int>(rng() % 100000);
  c.frames = 1 + static_cast<int>(rng() % 10);
  c.rms_px = 0.05 * (1.0 + u(rng));
  c.p95_px = 2.0 * c.rms_px;
  c.coverage = 0.5 * (1.0 + u(rng));
  c.board = "kalibr:6x6:0.088:0.3";
  c.date = "2026-12-13T03:30:00Z";
  c.tool_version = "0.1.0";
  return c;
}

// A file of this test's own: ctest runs the tests of this file in parallel processes.
std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::path(DIVCAM_BINARY_DIR) / "calibration_file_test" /
                   ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::create_directories(dir);
  return dir / name;
}

Calibration parse(const std::string& text) {
  const auto path = scratch("cam0.toml");
  std::ofstream(path) << text;
  return read_calibration(path);
}

std::string valid_text() {
  std::mt19937 rng(7);
  Calibration c = random_calibration(rng);
  c.model = LensModel::division;
  return format_calibration(c);
}

// Replaces the first `key = ...` line of the valid file with `replacement`.
std::string with_line(const std::string& key, const std::string& replacement) {
  std::string text = "\n" + valid_text();
  const std::size_t start = text.find("\n" + key + " = ");
  EXPECT_NE(start, std::string::npos) << "key " << key << " not in the file";
  if (start == std::string::npos) return valid_text();
  const std::size_t end = text.find('\n', start + 1);
  text.replace(start + 1, (end == std::string::npos ? text.size() : end) - start - 1, replacement);
  return text.substr(1);
}

void expect_error(const std::string& text, const std::vector<std::string>& fragments) {
  try {
    parse(text);
    ADD_FAILURE() << "accepted:\n" << text;
  } catch (const Error& e) {
    const std::string message = e.what();
    for (const auto& fragment : fragments) {
      EXPECT_NE(message.find(fragment), std::string::npos) << message << "\nlacks: " << fragment;
    }
  }
}

TEST(CalibrationFile, RoundTripKeepsEveryFieldExactly) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 50; ++trial) {
    const Calibration c = random_calibration(rng);
    const Calibration r = parse(format_calibration(c));
    EXPECT_EQ(r.model, c.model);
    EXPECT_EQ(r.alpha, c.alpha);
    EXPECT_EQ(r.alpha_sigma, c.alpha_sigma);
    if (c.model == LensModel::iterated2) {
      EXPECT_EQ(r.alpha1, c.alpha1);
      EXPECT_EQ(r.alpha2, c.alpha2);
    }
    EXPECT_EQ(r.c, c.c);
    EXPECT_EQ(r.alpha_hat, c.alpha_hat);
    EXPECT_EQ(r.center_px, c.center_px);
    EXPECT_EQ(r.width, c.width);
    EXPECT_EQ(r.height, c.height);
    EXPECT_EQ(r.lines, c.lines);
    EXPECT_EQ(r.points, c.points);
    EXPECT_EQ(r.frames, c.frames);
    EXPECT_EQ(r.rms_px, c.rms_px);
    EXPECT_EQ(r.p95_px, c.p95_px);
    EXPECT_EQ(r.coverage, c.coverage);
    EXPECT_EQ(r.board, c.board);
    EXPECT_EQ(r.date, c.date);
    EXPECT_EQ(r.tool_version, c.tool_version);
  }
}

TEST(CalibrationFile, WritesAndReadsAFile) {
  std::mt19937 rng(2);
  const Calibration c = random_calibration(rng);
  const auto path = scratch("written.toml");
  write_calibration(c, path);
  EXPECT_EQ(read_calibration(path).alpha, c.alpha);
}

TEST(CalibrationFile, MissingFileNamesThePath) {
  EXPECT_THROW(
      {
        try {
          read_calibration("/nonexistent/cam9.toml");
        } catch (const Error& e) {
          EXPECT_NE(std::string(e.what()).find("/nonexistent/cam9.toml"), std::string::npos);
          throw;
        }
      },
      Error);
}

TEST(CalibrationFile, SyntaxErrorNamesFileAndLine) {
  expect_error("format = \"divcam-calibration\"\nversion = = 1\n", {"cam0.toml:2:"});
}

TEST(CalibrationFile, WrongTypeNamesKeyAndValue) {
  expect_error(with_line("alpha", "alpha = \"strong\""), {"cam0.toml", "lens.alpha", "strong"});
  expect_error(with_line("width", "width = 12.5"), {"image.width", "12.5"});
  expect_error(with_line("center_px", "center_px = [1.0]"), {"lens.center_px", "two numbers"});
  expect_error(with_line("center_px", "center_px = [1e6, 0]"), {"lens.center_px", "within"});
  expect_error(with_line("lines", "lines = true"), {"fit.lines", "true"});
}

TEST(CalibrationFile, OutOfRangeValuesAreRefused) {
  expect_error(with_line("alpha_sigma", "alpha_sigma = -0.1"), {"lens.alpha_sigma", "-0.1", "allowed"});
  expect_error(with_line("height", "height = 0"), {"image.height", "0"});
  expect_error(with_line("coverage", "coverage = 1.5"), {"fit.coverage", "1.5"});
  expect_error(with_line("model", "model = \"brown\""), {"lens.model", "brown", "allowed: division, iterated2"});
  expect_error(with_line("alpha", "alpha = nan"), {"lens.alpha", "nan", "allowed"});
}

TEST(CalibrationFile, MissingKeyIsNamed) {
  expect_error(with_line("alpha", "# no alpha"), {"lens.alpha", "missing"});
  expect_error(with_line("format", "format = \"opencv\""), {"format", "opencv"});
  expect_error(with_line("version", "version = 2"), {"version", "2"});
}

TEST(CalibrationFile, IteratedModelNeedsBothParameters) {
  expect_error(with_line("model", "model = \"iterated2\""), {"lens.alpha1", "missing"});
}

TEST(CalibrationFile, UnknownKeyIsRefused) {
  expect_error(with_line("alpha", "alpha = 0.1\nalpah = 0.1"), {"cam0.toml", "unknown key", "lens.alpah"});
}

}  // namespace
}  // namespace divcam::calib
