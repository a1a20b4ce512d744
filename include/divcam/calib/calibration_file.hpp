// The calibration file: what `divcam calibrate` writes and what `divcamd`, `divcam
// measure --calib` and the remap LUT read. TOML, one file per camera:
//
//   format = "divcam-calibration"
//   version = 1
//   [image]  width = 1280, height = 720
//   [lens]   model = "division" | "iterated2", alpha, alpha_sigma, alpha1, alpha2,
//            c, alpha_hat, center_px = [du, dv]
//   [fit]    lines, points, frames, rms_px, p95_px, coverage
//   [source] board, date, tool_version
//
// Every value is checked on load; a wrong type, an out-of-range value or an unknown key
// throws divcam::Error naming the file, the line, the key and the value found
// (divcam::TomlTable). alpha1 and alpha2 are present only for model = "iterated2".
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "divcam/model/types.hpp"

namespace divcam::calib {

enum class LensModel {
  division,   // Eq. 3 with `alpha`
  iterated2,  // Eq. 34 with n = 2: x -> x / (1 + alpha1 x^2), then the same with alpha2
};

std::string_view name(LensModel model);  // "division", "iterated2"

struct Calibration {
  // Lens. `alpha` is always the best one-parameter fit (Eq. 3) in the normalised sensor
  // coordinates of Eq. 1, so a reader that only knows the division model can use any
  // file. With model == iterated2, `alpha1` and `alpha2` are the Eq. 34 parameters (the
  // first applied to the distorted point), and they describe the lens better.
  LensModel model = LensModel::division;
  double alpha = 0.0;
  double alpha_sigma = 0.0;  // one standard deviation of alpha (from the fit)
  double alpha1 = 0.0;
  double alpha2 = 0.0;
  // Adjusted focal length c (Sec. 3.2) in half sensor diagonals, and alpha_hat =
  // alpha c^2 (Eq. 5). c = 0 when it could not be estimated.
  double c = 0.0;
  double alpha_hat = 0.0;
  // Distortion center relative to the sensor center, in pixels (the Normalization's
  // center_offset_px); zero unless estimated with --center.
  model::Vec2 center_px = model::Vec2::Zero();

  // The image the calibration holds for (Eq. 1 depends on it).
  int width = 0;
  int height = 0;

  // Fit statistics: board lines and edge points used, frames they came from, the
  // straightness residual of the points after undistortion (distance to their fitted
  // line, in pixels of the distorted image), and the fraction of the image the points
  // cover (cells of a coarse grid that hold points).
  int lines = 0;
  int points = 0;
  int frames = 0;
  double rms_px = 0.0;
  double p95_px = 0.0;
  double coverage = 0.0;

  // Provenance.
  std::string board;         // the board spec string, e.g. "kalibr:6x6:0.088:0.3"
  std::string date;          // ISO 8601 UTC, e.g. "2026-12-13T03:30:00Z"
  std::string tool_version;  // divcam::kVersion of the writer
};

// Reads and checks a calibration file. Throws divcam::Error naming the file (and, for a
// bad value, the line, the key and the value) when it cannot be read, is not TOML,
// lacks a required key, holds an invalid value or an unknown key.
Calibration read_calibration(const std::filesystem::path& path);

// Writes the file (replacing it). Throws divcam::Error naming the file on I/O failure.
void write_calibration(const Calibration& calibration, const std::filesystem::path& path);
// The TOML text write_calibration writes.
std::string format_calibration(const Calibration& calibration);

}  // namespace divcam::calib
