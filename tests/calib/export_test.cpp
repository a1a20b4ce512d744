// The exported cameras against OpenCV: the file is read back by an independent parser
// (yaml-cpp, cv::FileStorage, Kalibr's camchain reader), its K and D go through
// cv::projectPoints / cv::undistortPoints / cv::fisheye::projectPoints, and the result is
// compared with the synthetic camera's own projection of the same rays (synth/camera.hpp,
// Eq. 2 and 6). The worst difference must be the residual the file states.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <optional>
#include <string>
#include <vector>

#include <unistd.h>

#include "divcam/calib/export.hpp"
#include "divcam/calib/lens.hpp"
#include "divcam/calib/opencv_reference.hpp"
#include "divcam/core/error.hpp"
#include "divcam/remap/undistort_map.hpp"
#include "divcam/synth/camera.hpp"

namespace divcam::calib {
namespace {

constexpr int kWidth = 640;
constexpr int kHeight = 480;
constexpr double kFocal = 1.1;  // c, half sensor diagonals

Calibration calibration(double alpha, model::Vec2 center_px = {4.3, -2.6}) {
  Calibration c = division_calibration(alpha, kWidth, kHeight);
  c.c = kFocal;
  c.alpha_hat = alpha * kFocal * kFocal;
  c.center_px = center_px;
  return c;
}

ExportOptions options_of(ExportFormat format, std::optional<DistortionModel> model = std::nullopt) {
  ExportOptions o;
  o.format = format;
  o.model = model;
  return o;
}

synth::Camera truth_camera(const Calibration& c) {
  synth::Camera camera;
  camera.width = c.width;
  camera.height = c.height;
  camera.c = c.c;
  camera.lens = synth::DivisionLens{c.alpha};
  camera.center_offset_px = c.center_px;
  return camera;
}

// The file's parsed camera, whatever the format.
struct ReadCamera {
  int width = 0, height = 0;
  cv::Matx33d K;
  std::vector<double> D;
  std::string model;
  double stated_residual_px = -1;
};

double stated_residual(const std::string& text) {
  const std::string statement = "# worst residual of the approximation over the image: ";
  const auto at = text.find(statement);
  if (at == std::string::npos) return -1;
  std::size_t length = 0;
  const double value = std::stod(text.substr(at + statement.size()), &length);
  return text.compare(at + statement.size() + length, 3, " px") == 0 ? value : -1;
}

std::vector<double> sequence(const YAML::Node& node) { return node.as<std::vector<double>>(); }

ReadCamera read_ros(const std::string& text) {
  const YAML::Node root = YAML::Load(text);
  ReadCamera read;
  read.width = root["image_width"].as<int>();
  read.height = root["image_height"].as<int>();
  EXPECT_EQ(root["camera_matrix"]["rows"].as<int>(), 3);
  EXPECT_EQ(root["camera_matrix"]["cols"].as<int>(), 3);
  const auto k = sequence(root["camera_matrix"]["data"]);
  EXPECT_EQ(k.size(), 9u);
  read.K = cv::Matx33d(k.data());
  read.D = sequence(root["distortion_coefficients"]["data"]);
  EXPECT_EQ(root["distortion_coefficients"]["cols"].as<std::size_t>(), read.D.size());
  read.model = root["distortion_model"].as<std::string>();
  EXPECT_EQ(sequence(root["rectification_matrix"]["data"]), (std::vector<double>{1, 0, 0, 0, 1, 0, 0, 0, 1}));
  const auto p = sequence(root["projection_matrix"]["data"]);
  EXPECT_EQ(p, (std::vector<double>{k[0], k[1], k[2], 0, k[3], k[4], k[5], 0, 0, 0, 1, 0}));
  read.stated_residual_px = stated_residual(text);
  return read;
}

ReadCamera read_opencv(const std::string& text) {
  cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  EXPECT_TRUE(fs.isOpened());
  ReadCamera read;
  fs["image_width"] >> read.width;
  fs["image_height"] >> read.height;
  cv::Mat K, D;
  fs["camera_matrix"] >> K;
  fs["distortion_coefficients"] >> D;
  fs["distortion_model"] >> read.model;
  read.K = cv::Matx33d(K);
  read.D.assign(D.begin<double>(), D.end<double>());
  double key_residual = -1;
  fs["worst_residual_px"] >> key_residual;
  read.stated_residual_px = stated_residual(text);
  EXPECT_NEAR(key_residual, read.stated_residual_px, 1e-9 * read.stated_residual_px);
  return read;
}

ReadCamera read_kalibr(const std::string& text) {
  const YAML::Node cam = YAML::Load(text)["cam0"];
  EXPECT_EQ(cam["camera_model"].as<std::string>(), "pinhole");
  ReadCamera read;
  const auto i = sequence(cam["intrinsics"]);
  EXPECT_EQ(i.size(), 4u);
  read.K = cv::Matx33d(i[0], 0, i[2], 0, i[1], i[3], 0, 0, 1);
  read.D = sequence(cam["distortion_coeffs"]);
  read.model = cam["distortion_model"].as<std::string>();
  const auto size = cam["resolution"].as<std::vector<int>>();
  read.width = size.at(0);
  read.height = size.at(1);
  read.stated_residual_px = stated_residual(text);
  return read;
}

ReadCamera read_back(const std::string& text, ExportFormat format) {
  switch (format) {
    case ExportFormat::opencv: return read_opencv(text);
    case ExportFormat::kalibr: return read_kalibr(text);
    case ExportFormat::ros: break;
  }
  return read_ros(text);
}

// Every second pixel of the image and its last row and column (not the fit's grid).
std::vector<int> every_second(int size) {
  std::vector<int> values;
  for (int i = 0; i < size - 1; i += 2) values.push_back(i);
  values.push_back(size - 1);
  return values;
}

// The pixels OpenCV's camera gives the rays of those pixels, through the model's projection.
struct Comparison {
  double worst_px = 0;
  double worst_inverse_px = 0;  // cv::undistortPoints, brought back by the truth (pinhole models)
};

Comparison compare_with_opencv(const ReadCamera& read, const synth::Camera& truth) {
  std::vector<cv::Point3d> rays;
  std::vector<cv::Point2d> pixels;
  for (int v : every_second(truth.height)) {
    for (int u : every_second(truth.width)) {
      const auto ray = truth.ray(model::Vec2(u, v));
      EXPECT_TRUE(ray.has_value());
      rays.emplace_back(ray->x() / ray->z(), ray->y() / ray->z(), 1.0);
      pixels.emplace_back(u, v);
    }
  }
  const cv::Mat K(read.K);
  const cv::Mat D(read.D, true);
  std::vector<cv::Point2d> projected;
  Comparison out;
  if (read.model == "equidistant") {
    cv::fisheye::projectPoints(rays, projected, cv::Vec3d::zeros(), cv::Vec3d::zeros(), K, D);
  } else {
    cv::projectPoints(rays, cv::Vec3d::zeros(), cv::Vec3d::zeros(), K, D, projected);
    std::vector<cv::Point2d> undistorted;
    cv::undistortPoints(pixels, undistorted, K, D, cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-14));
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      const auto back = truth.project(synth::Vec3(undistorted[i].x, undistorted[i].y, 1.0));
      EXPECT_TRUE(back.has_value());
      out.worst_inverse_px = std::max(out.worst_inverse_px, cv::norm(cv::Point2d(back->x(), back->y()) - pixels[i]));
    }
  }
  for (std::size_t i = 0; i < pixels.size(); ++i)
    out.worst_px = std::max(out.worst_px, cv::norm(projected[i] - pixels[i]));
  return out;
}

struct Case {
  ExportFormat format;
  std::optional<DistortionModel> model;
  double alpha;
  std::string expected_model;
  double max_residual_px;  // what the model achieves over a 640x480 image at c = 1.1
};

class RawExport : public ::testing::TestWithParam<Case> {};

TEST_P(RawExport, OpenCvProjectsRaysWhereTheLensDoesWithinTheStatedResidual) {
  const Case& t = GetParam();
  const Calibration c = calibration(t.alpha);
  const Export exported = export_calibration(c, options_of(t.format, t.model));
  const ReadCamera read = read_back(exported.text, t.format);

  EXPECT_EQ(read.width, kWidth);
  EXPECT_EQ(read.height, kHeight);
  EXPECT_EQ(read.model, t.expected_model);
  // f = c half diagonals (Eq. 2), the principal point at the distortion center (Eq. 1).
  const double f = kFocal * 0.5 * std::hypot(kWidth, kHeight);
  EXPECT_NEAR(read.K(0, 0), f, 1e-6);
  EXPECT_NEAR(read.K(1, 1), f, 1e-6);
  EXPECT_NEAR(read.K(0, 2), (kWidth - 1) / 2.0 + 4.3, 1e-9);
  EXPECT_NEAR(read.K(1, 2), (kHeight - 1) / 2.0 - 2.6, 1e-9);
  EXPECT_EQ(read.K(0, 1), 0.0);
  if (read.model != "equidistant") {  // radial only: p1 = p2 = 0
    EXPECT_EQ(read.D.at(2), 0.0);
    EXPECT_EQ(read.D.at(3), 0.0);
  }

  const Comparison measured = compare_with_opencv(read, truth_camera(c));
  ASSERT_GT(read.stated_residual_px, 0.0);
  EXPECT_NEAR(read.stated_residual_px, exported.camera.worst_residual_px, 1e-6 * exported.camera.worst_residual_px);
  EXPECT_NEAR(measured.worst_px, read.stated_residual_px, 0.03 * read.stated_residual_px + 1e-5)
      << "the file states " << read.stated_residual_px << " px";
  EXPECT_LE(read.stated_residual_px, t.max_residual_px);
  // cv::undistortPoints' ray, brought back by the truth, misses by the residual at that ray:
  // for a border pixel it may lie a little beyond the image's rays, past the fit's range.
  if (read.model != "equidistant") {
    EXPECT_LE(measured.worst_inverse_px, 1.1 * read.stated_residual_px + 1e-5);
  }
}

INSTANTIATE_TEST_SUITE_P(
    FormatsModelsAndLenses, RawExport,
    ::testing::Values(Case{ExportFormat::ros, DistortionModel::plumb_bob, -0.2, "plumb_bob", 1.0},
                      Case{ExportFormat::ros, DistortionModel::plumb_bob, 0.15, "plumb_bob", 1.0},
                      Case{ExportFormat::ros, std::nullopt, -0.2, "rational_polynomial", 0.01},
                      Case{ExportFormat::ros, std::nullopt, 0.15, "rational_polynomial", 0.01},
                      Case{ExportFormat::ros, DistortionModel::equidistant, -0.2, "equidistant", 0.1},
                      Case{ExportFormat::opencv, DistortionModel::plumb_bob, -0.2, "plumb_bob", 1.0},
                      Case{ExportFormat::opencv, DistortionModel::plumb_bob, 0.15, "plumb_bob", 1.0},
                      Case{ExportFormat::opencv, std::nullopt, -0.2, "rational_polynomial", 0.01},
                      Case{ExportFormat::kalibr, DistortionModel::radtan, -0.2, "radtan", 5.0},
                      Case{ExportFormat::kalibr, DistortionModel::radtan, 0.15, "radtan", 5.0},
                      Case{ExportFormat::kalibr, std::nullopt, -0.2, "equidistant", 0.1},
                      Case{ExportFormat::kalibr, std::nullopt, 0.15, "equidistant", 0.2}));

TEST(RawExport, AWeakLensGivesTheTaylorCoefficientsOfEq6) {
  // Eq. 6 as a series in s = |xi|^2 is 1 + a s + 2 a^2 s^2 + 5 a^3 s^3 + ... (the Catalan
  // numbers), with a = alpha_hat = alpha c^2 (Eq. 5) once xi is measured in focal lengths.
  const Calibration c = calibration(-0.01);
  const double a = c.alpha * c.c * c.c;
  const PinholeCamera k = fit_raw_camera(c, DistortionModel::plumb_bob);
  EXPECT_NEAR(k.coefficients[0], a, 1e-3 * std::abs(a));
  EXPECT_NEAR(k.coefficients[1], 2 * a * a, 0.05 * 2 * a * a);
  EXPECT_LT(k.worst_residual_px, 1e-3);
}

TEST(RawExport, KalibrsEquidistantFileReadsBackThroughTheCamchainReader) {
  const Calibration c = calibration(-0.2);
  const Export exported = export_calibration(c, options_of(ExportFormat::kalibr, DistortionModel::equidistant));
  const auto path = std::filesystem::temp_directory_path() / ("divcam-export-" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(path) << exported.text;
  const FisheyeCamera read = load_fisheye_camchain(path.string());
  std::filesystem::remove(path);
  EXPECT_EQ(read.width, kWidth);
  EXPECT_EQ(read.height, kHeight);
  EXPECT_NEAR(read.fx, exported.camera.fx, 1e-6);
  EXPECT_NEAR(read.cy, exported.camera.cy, 1e-6);
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(read.k[static_cast<std::size_t>(i)], exported.camera.coefficients[static_cast<std::size_t>(i)],
                1e-9);
}

class UndistortedExport : public ::testing::TestWithParam<std::tuple<double, std::string>> {};

TEST_P(UndistortedExport, OpenCvProjectsEachOutputPixelsRayOntoThatPixel) {
  // The remap's LUT says which source pixel each output pixel shows; the truth camera's ray
  // through that source pixel, projected with the exported K and zero D, must land on the
  // output pixel (within the LUT's 1/256 px).
  const auto& [alpha, policy] = GetParam();
  const Calibration c = calibration(alpha);
  const remap::OutputGeometry geometry = remap::parse_output_geometry(policy);
  ExportOptions options;
  options.undistorted = true;
  options.geometry = geometry;
  const Export exported = export_calibration(c, options);
  const ReadCamera read = read_ros(exported.text);
  EXPECT_EQ(read.D, std::vector<double>(5, 0.0));
  EXPECT_EQ(read.stated_residual_px, 0.0);

  const Lens lens = lens_of(c, kWidth, kHeight);
  const remap::UndistortMap map(lens.normalization, lens.radial, geometry);
  EXPECT_EQ(read.width, map.width());
  EXPECT_EQ(read.height, map.height());
  const synth::Camera truth = truth_camera(c);
  std::vector<cv::Point3d> rays;
  std::vector<cv::Point2d> pixels;
  std::vector<remap::SourcePosition> scratch(static_cast<std::size_t>(map.width()));
  for (int v = 0; v < map.height(); v += 7) {
    const remap::SourcePosition* row = map.row(v, scratch.data());
    for (int u = 0; u < map.width(); u += 7) {
      if (!map.valid(row[u])) continue;
      const model::Vec2 source(row[u].x / double(remap::UndistortMap::kOne), row[u].y / double(remap::UndistortMap::kOne));
      const auto ray = truth.ray(source);
      ASSERT_TRUE(ray.has_value());
      rays.emplace_back(ray->x() / ray->z(), ray->y() / ray->z(), 1.0);
      pixels.emplace_back(u, v);
    }
  }
  ASSERT_GT(rays.size(), 1000u);
  std::vector<cv::Point2d> projected;
  cv::projectPoints(rays, cv::Vec3d::zeros(), cv::Vec3d::zeros(), cv::Mat(read.K), cv::Mat(read.D, true), projected);
  double worst = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) worst = std::max(worst, cv::norm(projected[i] - pixels[i]));
  EXPECT_LT(worst, 0.01) << policy;
}

INSTANTIATE_TEST_SUITE_P(BarrelAndPincushion, UndistortedExport,
                         ::testing::Combine(::testing::Values(-0.2, 0.15),
                                            ::testing::Values("center", "fit", "crop", "scale:0.7")));

TEST(ExportErrors, SayWhatIsMissingOrImpossible) {
  const auto message = [](const Calibration& c, const ExportOptions& o) -> std::string {
    try {
      export_calibration(c, o);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  Calibration no_focal = calibration(-0.2);
  no_focal.c = 0;
  EXPECT_NE(message(no_focal, {}).find("no adjusted focal length c"), std::string::npos);
  // alpha = -1.5: the corners (|x|^2 = 1) lie beyond C_alpha, |x|^2 = 1 / 1.5.
  EXPECT_NE(message(calibration(-1.5, {0, 0}), {}).find("singular circle"), std::string::npos);
  // alpha = 1.5: past the fold |x|^2 = 1 / alpha.
  EXPECT_NE(message(calibration(1.5, {0, 0}), {}).find("fold"), std::string::npos);
  EXPECT_NE(message(calibration(-0.2), options_of(ExportFormat::kalibr, DistortionModel::plumb_bob))
                .find("the kalibr format takes the distortion model equidistant, radtan, not plumb_bob"),
            std::string::npos);
  ExportOptions spaced;
  spaced.camera_name = "a b";
  EXPECT_NE(message(calibration(-0.2), spaced).find("camera name"), std::string::npos);
  EXPECT_THROW(parse_export_format("matlab"), Error);
  EXPECT_THROW(parse_distortion_model("kb4"), Error);
}

}  // namespace
}  // namespace divcam::calib
