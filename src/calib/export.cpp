#include "divcam/calib/export.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>

#include "divcam/calib/lens.hpp"
#include "divcam/core/error.hpp"
#include "divcam/remap/undistort_map.hpp"

namespace divcam::calib {
namespace {

// Grid points along each side of the image, borders and corners included.
constexpr int kGridPoints = 257;
// Iterations of the rational fit's reweighting (Sanathanan-Koerner): the linearised
// residual N - rho D is divided by the previous D, which settles in a few rounds.
constexpr int kRationalRounds = 8;

// A pixel of the fit grid as radii in focal lengths about the principal point: r of the
// undistorted ray (|xi| / c, Eq. 2) and rho of the distorted pixel (|x| / c).
struct RadialSample {
  double r;
  double rho;
};

void require_focal_length(const Calibration& c) {
  if (!(c.c > 0))
    throw Error(
        "the calibration has no adjusted focal length c (Sec. 3.2; the board views were too square to "
        "observe it), which a pinhole camera matrix needs");
}

std::vector<RadialSample> grid_samples(const Calibration& c) {
  const Lens lens = lens_of(c, c.width, c.height);
  const int nu = std::min(c.width, kGridPoints), nv = std::min(c.height, kGridPoints);
  std::vector<RadialSample> samples;
  samples.reserve(static_cast<std::size_t>(nu) * nv);
  for (int j = 0; j < nv; ++j) {
    for (int i = 0; i < nu; ++i) {
      const model::Vec2 pixel(nu > 1 ? i * (c.width - 1.0) / (nu - 1) : 0.0,
                              nv > 1 ? j * (c.height - 1.0) / (nv - 1) : 0.0);
      const model::Vec2 x = lens.normalization.to_normalized(pixel);
      // Eq. 3 must be one-to-one here: Eq. 6 brings the pixel back (Sec. 4.7).
      const auto undistort = lens.radial.undistort_factor(x.squaredNorm());
      const auto back = undistort ? lens.radial.distort_factor(x.squaredNorm() * *undistort * *undistort)
                                  : std::nullopt;
      if (!undistort || *undistort <= 0 || !back || std::abs(*undistort * *back - 1.0) > 1e-9) {
        char text[200];
        std::snprintf(text, sizeof text,
                      "pixel (%.1f, %.1f) lies beyond the lens's singular circle or fold (Sec. 4.7): no "
                      "pinhole camera sees it",
                      pixel.x(), pixel.y());
        throw Error(text);
      }
      samples.push_back({x.norm() * *undistort / c.c, x.norm() / c.c});
    }
  }
  return samples;
}

// The fitted radial map r -> rho of a model: OpenCV's (1 + k1 s + k2 s^2 + k3 s^3) /
// (1 + k4 s + k5 s^2 + k6 s^3) with s = r^2, or the equidistant theta (1 + k1 theta^2 +
// ... + k4 theta^8) with theta = atan r.
struct RadialFit {
  DistortionModel model;
  std::vector<double> k;  // k1, k2, ... (no p1, p2)

  double rho(double r) const {
    if (model == DistortionModel::equidistant) {
      const double theta = std::atan(r), t2 = theta * theta;
      return theta * (1 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
    }
    return r * polynomial(r * r, 0) / polynomial(r * r, 3);
  }
  // 1 + k[first] s + k[first + 1] s^2 + k[first + 2] s^3, the terms the model has.
  double polynomial(double s, std::size_t first) const {
    double sum = 0;
    for (std::size_t i = std::min(k.size(), first + 3); i-- > first;) sum = (sum + k[i]) * s;
    return 1 + sum;
  }
};

std::size_t radial_terms(DistortionModel model) {
  switch (model) {
    case DistortionModel::radtan: return 2;
    case DistortionModel::plumb_bob: return 3;
    case DistortionModel::rational_polynomial: return 6;
    case DistortionModel::equidistant: return 4;
  }
  return 0;
}

Eigen::VectorXd least_squares(const Eigen::MatrixXd& a, const Eigen::VectorXd& b) {
  return a.colPivHouseholderQr().solve(b);
}

// Linear least squares of the radial distance between the model and the samples.
RadialFit fit_radial(const std::vector<RadialSample>& samples, DistortionModel model) {
  const std::size_t terms = radial_terms(model);
  const auto n = static_cast<Eigen::Index>(samples.size());
  Eigen::MatrixXd a(n, static_cast<Eigen::Index>(terms));
  Eigen::VectorXd b(n);
  RadialFit fit{model, std::vector<double>(terms, 0.0)};
  const auto take = [&](const Eigen::VectorXd& k) { fit.k.assign(k.data(), k.data() + k.size()); };
  if (model == DistortionModel::equidistant) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto& p = samples[static_cast<std::size_t>(i)];
      const double theta = std::atan(p.r), t2 = theta * theta;
      double power = theta;
      for (Eigen::Index j = 0; j < a.cols(); ++j) a(i, j) = power *= t2;
      b(i) = p.rho - theta;
    }
    take(least_squares(a, b));
    return fit;
  }
  if (model != DistortionModel::rational_polynomial) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto& p = samples[static_cast<std::size_t>(i)];
      double power = p.r;
      for (Eigen::Index j = 0; j < a.cols(); ++j) a(i, j) = power *= p.r * p.r;
      b(i) = p.rho - p.r;
    }
    take(least_squares(a, b));
    return fit;
  }
  // r N(s) - rho D(s) = 0 is linear in k1..k6; weighting it by 1 / D of the previous round
  // makes it the radial distance rho_fit - rho once D settles.
  for (int round = 0; round < kRationalRounds; ++round) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto& p = samples[static_cast<std::size_t>(i)];
      const double s = p.r * p.r;
      const double weight = 1 / fit.polynomial(s, 3);
      double power = 1;
      for (Eigen::Index j = 0; j < 3; ++j) {
        power *= s;
        a(i, j) = weight * p.r * power;
        a(i, j + 3) = -weight * p.rho * power;
      }
      b(i) = weight * (p.rho - p.r);
    }
    take(least_squares(a, b));
  }
  return fit;
}

std::vector<double> opencv_order(const RadialFit& fit) {
  const auto& k = fit.k;
  switch (fit.model) {
    case DistortionModel::radtan: return {k[0], k[1], 0.0, 0.0};
    case DistortionModel::plumb_bob: return {k[0], k[1], 0.0, 0.0, k[2]};
    case DistortionModel::rational_polynomial: return {k[0], k[1], 0.0, 0.0, k[2], k[3], k[4], k[5]};
    case DistortionModel::equidistant: return k;
  }
  return k;
}

std::size_t coefficient_count(DistortionModel model) {
  return opencv_order(RadialFit{model, std::vector<double>(radial_terms(model), 0.0)}).size();
}

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.12g", value);
  return text;
}

std::string list(const std::vector<double>& values) {
  std::string text = "[";
  for (std::size_t i = 0; i < values.size(); ++i) text += (i ? ", " : "") + number(values[i]);
  return text + "]";
}

std::string lens_name(const Calibration& c) {
  if (c.model == LensModel::iterated2)
    return "iterated2 lens (alpha1 " + number(c.alpha1) + ", alpha2 " + number(c.alpha2) + ", Eq. 34 / 35)";
  return "division lens (alpha " + number(c.alpha) + ", Eq. 3 / 6)";
}

// The comment lines every format starts with: what camera it is and the residual.
std::vector<std::string> comments(const Calibration& c, const PinholeCamera& camera,
                                  const remap::OutputGeometry& geometry) {
  const std::string what =
      camera.undistorted
          ? "divcam: the undistorted output (policy " + remap::to_string(geometry) +
                "), a pinhole camera with no distortion, of the " + lens_name(c)
          : "divcam: the raw camera, " + std::string(name(camera.model)) + " fitted to the " + lens_name(c) +
                " over a " + std::to_string(std::min(c.width, kGridPoints)) + "x" +
                std::to_string(std::min(c.height, kGridPoints)) + " grid of the image";
  return {what, "worst residual of the approximation over the image: " + number(camera.worst_residual_px) + " px"};
}

std::string header(const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& line : lines) text += "# " + line + "\n";
  return text;
}

// camera_calibration_parsers' camera_info layout.
std::string ros_yaml(const PinholeCamera& k, const std::vector<std::string>& notes, const std::string& name) {
  const auto matrix = [](int rows, int cols, const std::vector<double>& data) {
    return "\n  rows: " + std::to_string(rows) + "\n  cols: " + std::to_string(cols) + "\n  data: " + list(data) +
           "\n";
  };
  return header(notes) + "image_width: " + std::to_string(k.width) + "\nimage_height: " + std::to_string(k.height) +
         "\ncamera_name: " + name + "\ncamera_matrix:" + matrix(3, 3, {k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1}) +
         "distortion_model: " + std::string(calib::name(k.model)) + "\ndistortion_coefficients:" +
         matrix(1, static_cast<int>(k.coefficients.size()), k.coefficients) +
         "rectification_matrix:" + matrix(3, 3, {1, 0, 0, 0, 1, 0, 0, 0, 1}) +
         "projection_matrix:" + matrix(3, 4, {k.fx, 0, k.cx, 0, 0, k.fy, k.cy, 0, 0, 0, 1, 0});
}

std::string opencv_yaml(const PinholeCamera& k, const std::vector<std::string>& notes) {
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  for (const auto& line : notes) fs.writeComment(line);
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  fs << "image_width" << k.width << "image_height" << k.height << "camera_matrix" << K;
  fs << "distortion_model" << std::string(name(k.model));
  fs << "distortion_coefficients" << cv::Mat(k.coefficients, true).reshape(1, 1);
  fs << "worst_residual_px" << k.worst_residual_px;
  return fs.releaseAndGetString();
}

// Kalibr's camchain: radtan is k1 k2 p1 p2, equidistant k1..k4.
std::string kalibr_yaml(const PinholeCamera& k, const std::vector<std::string>& notes) {
  return header(notes) + "cam0:\n  camera_model: pinhole\n  intrinsics: " + list({k.fx, k.fy, k.cx, k.cy}) +
         "\n  distortion_model: " + std::string(name(k.model)) + "\n  distortion_coeffs: " + list(k.coefficients) +
         "\n  resolution: [" + std::to_string(k.width) + ", " + std::to_string(k.height) + "]\n";
}

std::string choices(const std::vector<std::string_view>& names) {
  std::string text;
  for (std::size_t i = 0; i < names.size(); ++i) text += (i ? ", " : "") + std::string(names[i]);
  return text;
}

}  // namespace

std::string_view name(DistortionModel model) {
  switch (model) {
    case DistortionModel::plumb_bob: return "plumb_bob";
    case DistortionModel::rational_polynomial: return "rational_polynomial";
    case DistortionModel::radtan: return "radtan";
    case DistortionModel::equidistant: return "equidistant";
  }
  return "?";
}

DistortionModel parse_distortion_model(std::string_view text) {
  for (auto model : {DistortionModel::plumb_bob, DistortionModel::rational_polynomial, DistortionModel::radtan,
                     DistortionModel::equidistant})
    if (text == name(model)) return model;
  throw Error("distortion model must be plumb_bob, rational_polynomial, radtan or equidistant, got '" +
              std::string(text) + "'");
}

std::string_view name(ExportFormat format) {
  switch (format) {
    case ExportFormat::ros: return "ros";
    case ExportFormat::opencv: return "opencv";
    case ExportFormat::kalibr: return "kalibr";
  }
  return "?";
}

ExportFormat parse_export_format(std::string_view text) {
  for (auto format : {ExportFormat::ros, ExportFormat::opencv, ExportFormat::kalibr})
    if (text == name(format)) return format;
  throw Error("export format must be ros, opencv or kalibr, got '" + std::string(text) + "'");
}

const std::vector<DistortionModel>& models_of(ExportFormat format) {
  using enum DistortionModel;
  static const std::vector<DistortionModel> ros{rational_polynomial, plumb_bob, equidistant};
  static const std::vector<DistortionModel> opencv{rational_polynomial, plumb_bob};
  static const std::vector<DistortionModel> kalibr{equidistant, radtan};
  switch (format) {
    case ExportFormat::opencv: return opencv;
    case ExportFormat::kalibr: return kalibr;
    case ExportFormat::ros: break;
  }
  return ros;
}

PinholeCamera fit_raw_camera(const Calibration& c, DistortionModel model) {
  require_focal_length(c);
  const std::vector<RadialSample> samples = grid_samples(c);
  const RadialFit fit = fit_radial(samples, model);
  PinholeCamera camera;
  camera.width = c.width;
  camera.height = c.height;
  // Eq. 2 with Eq. 1: pixel = f x / c + the distortion center, f = c half diagonals.
  const model::Normalization normalization(c.width, c.height, c.center_px);
  camera.fx = camera.fy = c.c * normalization.pixels_per_unit();
  const model::Vec2 center = normalization.to_pixel(model::Vec2::Zero());
  camera.cx = center.x();
  camera.cy = center.y();
  camera.model = model;
  camera.coefficients = opencv_order(fit);
  for (const auto& p : samples)
    camera.worst_residual_px = std::max(camera.worst_residual_px, camera.fx * std::abs(fit.rho(p.r) - p.rho));
  if (!std::isfinite(camera.worst_residual_px))
    throw Error(std::string(name(model)) + " cannot be fitted to this lens over the image");
  return camera;
}

PinholeCamera undistorted_camera(const Calibration& c, const remap::OutputGeometry& geometry,
                                 DistortionModel model) {
  require_focal_length(c);
  const Lens lens = lens_of(c, c.width, c.height);
  const remap::UndistortMap map(lens.normalization, lens.radial, geometry);
  PinholeCamera camera;
  camera.width = map.width();
  camera.height = map.height();
  // Output pixels are scale / pixels_per_unit apart on the scene plane (output_geometry.hpp),
  // which lies at distance c (Eq. 2).
  camera.fx = camera.fy = c.c * lens.normalization.pixels_per_unit() / map.scale();
  camera.cx = map.principal_point().x();
  camera.cy = map.principal_point().y();
  camera.model = model;
  camera.coefficients.assign(coefficient_count(model), 0.0);
  camera.undistorted = true;
  return camera;
}

Export export_calibration(const Calibration& c, const ExportOptions& options) {
  const auto& allowed = models_of(options.format);
  // The undistorted output has no distortion to fit: it takes the plain model its readers
  // expect of a rectified image (ROS's plumb_bob with D = 0).
  const DistortionModel plain =
      options.format == ExportFormat::kalibr ? DistortionModel::radtan : DistortionModel::plumb_bob;
  const DistortionModel model = options.model.value_or(options.undistorted ? plain : allowed.front());
  if (std::find(allowed.begin(), allowed.end(), model) == allowed.end()) {
    std::vector<std::string_view> names;
    for (auto m : allowed) names.push_back(name(m));
    throw Error("the " + std::string(name(options.format)) + " format takes the distortion model " +
                choices(names) + ", not " + std::string(name(model)));
  }
  const std::string& camera_name = options.camera_name;
  if (camera_name.empty() || !std::all_of(camera_name.begin(), camera_name.end(), [](unsigned char ch) {
        return std::isalnum(ch) || ch == '_' || ch == '-';
      }))
    throw Error("the camera name must be letters, digits, '_' and '-', got '" + camera_name + "'");
  Export out;
  out.camera = options.undistorted ? undistorted_camera(c, options.geometry, model) : fit_raw_camera(c, model);
  const auto notes = comments(c, out.camera, options.geometry);
  switch (options.format) {
    case ExportFormat::ros: out.text = ros_yaml(out.camera, notes, camera_name); break;
    case ExportFormat::opencv: out.text = opencv_yaml(out.camera, notes); break;
    case ExportFormat::kalibr: out.text = kalibr_yaml(out.camera, notes); break;
  }
  return out;
}

std::string summary(const Export& exported, ExportFormat format) {
  const char* file = format == ExportFormat::ros      ? "camera_info"
                     : format == ExportFormat::opencv ? "FileStorage"
                                                      : "camchain";
  const PinholeCamera& k = exported.camera;
  return std::string(name(format)) + " " + file + " of the " + (k.undistorted ? "undistorted output" : "raw camera") +
         ", " + std::string(name(k.model)) + ": worst residual " + number(k.worst_residual_px) +
         " px over the image";
}

}  // namespace divcam::calib
