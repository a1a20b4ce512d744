// A calibration as other tools read it: a pinhole camera matrix K with one of their
// distortion models, and the files of ROS (camera_info YAML), OpenCV (FileStorage YAML)
// and Kalibr (camchain YAML).
//
// divcam's lens is radial about the distortion center, and Eq. 2 puts a camera-frame
// point X on the scene plane at xi = c (X/Z, Y/Z), so the camera is a pinhole with
// f = c * half the sensor diagonal in pixels (square pixels) and the principal point at
// the distortion center. The undistorted output of the remap is that pinhole exactly
// (D = 0). The raw frames are not: the tools' polynomials cannot express Eq. 6, so their
// coefficients are fitted by linear least squares over a grid spanning the image, and the
// worst distance between the fitted camera's projection and divcam's lens over that grid
// is stated with them.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "divcam/calib/calibration_file.hpp"
#include "divcam/remap/output_geometry.hpp"

namespace divcam::calib {

enum class DistortionModel {
  plumb_bob,            // OpenCV's k1 k2 p1 p2 k3 (ROS "plumb_bob")
  rational_polynomial,  // OpenCV's k1 k2 p1 p2 k3 k4 k5 k6 (ROS "rational_polynomial")
  radtan,               // Kalibr's k1 k2 p1 p2 (OpenCV's with k3 = 0)
  equidistant,          // Kalibr's and cv::fisheye's k1..k4 of the ray angle theta
};

std::string_view name(DistortionModel model);
// Throws divcam::Error naming the text and the models.
DistortionModel parse_distortion_model(std::string_view text);

struct PinholeCamera {
  int width = 0;
  int height = 0;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;  // OpenCV's pixel-center convention
  DistortionModel model = DistortionModel::plumb_bob;
  std::vector<double> coefficients;  // in the model's order (above); p1 = p2 = 0
  bool undistorted = false;          // the remap's output rather than the raw frames
  // The largest distance in pixels between this camera's projection of a ray and the
  // pixel divcam's lens gives it, over the fit grid; 0 for the undistorted output.
  double worst_residual_px = 0.0;
};

// The raw camera with `model` fitted to the calibration's lens (Eq. 3 / 6, or Eq. 34 / 35
// for iterated2). Throws divcam::Error when the calibration has no focal length (c = 0)
// or part of the image lies beyond the lens's singular circle or fold (Sec. 4.7), where
// no pinhole camera sees it.
PinholeCamera fit_raw_camera(const Calibration& c, DistortionModel model);

// The remap's output for `geometry` (remap/output_geometry.hpp): K from c and the
// solved scale, the principal point where the output shows the distortion center,
// `model` with every coefficient zero. Throws divcam::Error for c = 0 or a policy the
// lens cannot meet.
PinholeCamera undistorted_camera(const Calibration& c, const remap::OutputGeometry& geometry,
                                 DistortionModel model);

enum class ExportFormat { ros, opencv, kalibr };

std::string_view name(ExportFormat format);
// Throws divcam::Error naming the text and the formats.
ExportFormat parse_export_format(std::string_view text);
// The format's models, the first its default: ros rational_polynomial, plumb_bob,
// equidistant; opencv rational_polynomial, plumb_bob; kalibr equidistant, radtan. The
// defaults are the ones that follow Eq. 6 closely: for alpha = -0.3 over 1280x720 the
// rational model misses by 2e-4 px, the equidistant one by 0.01 px, plumb_bob by 5.6 px
// and radtan by 21 px. The undistorted output defaults to plumb_bob (kalibr: radtan) with
// D = 0.
const std::vector<DistortionModel>& models_of(ExportFormat format);

struct ExportOptions {
  ExportFormat format = ExportFormat::ros;
  bool undistorted = false;               // the remap's output of `geometry`, else the raw camera
  std::optional<DistortionModel> model;   // default: models_of(format)'s first
  remap::OutputGeometry geometry;         // for `undistorted`
  std::string camera_name = "divcam";
};

struct Export {
  PinholeCamera camera;
  std::string text;  // the file
};

// The camera of `options` and its file. Throws divcam::Error for a model the format does
// not know, besides what fit_raw_camera and undistorted_camera throw.
Export export_calibration(const Calibration& c, const ExportOptions& options);

// "ros camera_info, raw camera, plumb_bob: worst residual 0.0123 px over the image".
std::string summary(const Export& exported, ExportFormat format);

}  // namespace divcam::calib
