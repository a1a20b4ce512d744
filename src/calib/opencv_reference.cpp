#include "divcam/calib/opencv_reference.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <map>
#include <opencv2/calib3d.hpp>

#include "divcam/core/error.hpp"
#include "divcam/model/normalization.hpp"

namespace divcam::calib {

std::optional<OpenCvK1Result> calibrate_opencv_k1(const board::Board& board,
                                                  const std::vector<FrameObservation>& frames,
                                                  const std::vector<EdgeLine>& lines, int width,
                                                  int height, int min_views) {
  std::map<int, const board::Tag*> tags;
  for (const auto& tag : board.tags()) tags[tag.id] = &tag;
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (const auto& frame : frames) {
    if (!frame.kept || frame.tags.size() < 2) continue;
    auto& o = object.emplace_back();
    auto& i = image.emplace_back();
    for (const auto& detection : frame.tags) {
      const board::Tag& tag = *tags.at(detection.id);
      for (std::size_t k = 0; k < 4; ++k) {
        o.emplace_back(static_cast<float>(tag.corners[k].x()), static_cast<float>(tag.corners[k].y()), 0.0f);
        i.emplace_back(static_cast<float>(detection.corners[k].x()), static_cast<float>(detection.corners[k].y()));
      }
    }
  }
  if (static_cast<int>(object.size()) < min_views) return std::nullopt;

  cv::Mat camera = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat distortion = cv::Mat::zeros(5, 1, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  OpenCvK1Result out;
  out.views = static_cast<int>(object.size());
  out.reprojection_rms_px = cv::calibrateCamera(
      object, image, cv::Size(width, height), camera, distortion, rvecs, tvecs,
      cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3 | cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_ASPECT_RATIO);
  out.k1 = distortion.at<double>(0);
  out.focal_px = camera.at<double>(0, 0);

  // Undistort the edge points to pixels of the ideal camera (P = K) and fit lines: the
  // same straightness fit as divcam's "before" (lens held at alpha = 0).
  std::vector<EdgeLine> straightened;
  for (const auto& line : lines) {
    std::vector<cv::Point2d> in, undistorted;
    for (const Vec2& p : line.points) in.emplace_back(p.x(), p.y());
    cv::undistortPoints(in, undistorted, camera, distortion, cv::noArray(), camera);
    EdgeLine& s = straightened.emplace_back();
    s.board_line = line.board_line;
    for (const auto& q : undistorted) s.points.emplace_back(q.x, q.y);
  }
  const LensFit fit = fit_lens(straightened, width, height, {}, {.alpha = false});
  out.straightness = {fit.rms_px, fit.p95_px};
  return out;
}

FisheyeCamera load_fisheye_camchain(const std::string& path, const std::string& camera) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw Error(path + ": not a readable YAML file: " + e.msg);
  }
  const YAML::Node cam = root[camera];
  if (!cam || !cam.IsMap()) throw Error(path + ": no camera '" + camera + "' (a Kalibr camchain has cam0, cam1, ...)");
  const auto text = [&](const char* key) { return cam[key] ? cam[key].as<std::string>() : std::string(); };
  if (text("camera_model") != "pinhole" || text("distortion_model") != "equidistant")
    throw Error(path + ": " + camera + " is '" + text("camera_model") + "' with '" + text("distortion_model") +
                "' distortion; only pinhole with equidistant (OpenCV's fisheye model) is read");
  const auto numbers = [&](const char* key, std::size_t count) {
    std::vector<double> v;
    try {
      if (cam[key] && cam[key].IsSequence())
        for (const auto& x : cam[key]) v.push_back(x.as<double>());
    } catch (const YAML::Exception&) {
      v.clear();
    }
    if (v.size() != count)
      throw Error(path + ": " + camera + "." + key + " must be a list of " + std::to_string(count) + " numbers");
    return v;
  };
  const auto intrinsics = numbers("intrinsics", 4);
  const auto coeffs = numbers("distortion_coeffs", 4);
  const auto resolution = numbers("resolution", 2);
  FisheyeCamera out{intrinsics[0], intrinsics[1], intrinsics[2], intrinsics[3],
                    {coeffs[0], coeffs[1], coeffs[2], coeffs[3]}, static_cast<int>(resolution[0]),
                    static_cast<int>(resolution[1])};
  if (!(out.fx > 0.0 && out.fy > 0.0 && out.width > 0 && out.height > 0))
    throw Error(path + ": " + camera + " needs positive focal lengths and resolution");
  return out;
}

ReferenceStraightness fisheye_straightness(const FisheyeCamera& camera, const BoardCalibration& result) {
  const Calibration& c = result.calibration;
  if (camera.width != c.width || camera.height != c.height)
    throw Error("the reference camera is " + std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                ", the calibration's frames " + std::to_string(c.width) + "x" + std::to_string(c.height));
  const cv::Matx33d k(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  const cv::Vec4d d(camera.k[0], camera.k[1], camera.k[2], camera.k[3]);
  const model::Normalization norm(c.width, c.height);
  const std::array<double, 4> edges{0.0, 0.4, 0.7, 10.0};
  std::array<double, 3> division_sq{}, reference_sq{};
  std::array<int, 3> counts{};
  std::vector<double> all;
  for (std::size_t l = 0; l < result.lines.size(); ++l) {
    const EdgeLine& line = result.lines[l];
    const LineFit& fit = result.fit.lines[l];
    std::vector<cv::Point2d> in, undistorted;
    std::vector<double> division;
    for (std::size_t i = 0; i < line.points.size(); ++i) {
      if (!fit.inlier[i]) continue;
      in.emplace_back(line.points[i].x(), line.points[i].y());
      division.push_back(fit.residuals_px[i]);
    }
    if (in.size() < 3) continue;
    cv::fisheye::undistortPoints(in, undistorted, k, d);
    // Total least squares in the normalised pinhole plane.
    cv::Point2d mean(0, 0);
    for (const auto& q : undistorted) mean += q;
    mean *= 1.0 / static_cast<double>(undistorted.size());
    double sxx = 0, sxy = 0, syy = 0;
    for (const auto& q : undistorted) {
      sxx += (q.x - mean.x) * (q.x - mean.x);
      sxy += (q.x - mean.x) * (q.y - mean.y);
      syy += (q.y - mean.y) * (q.y - mean.y);
    }
    const double angle = 0.5 * std::atan2(2.0 * sxy, sxx - syy);
    const cv::Point2d along(std::cos(angle), std::sin(angle));
    std::vector<cv::Point2d> feet, back;
    for (const auto& q : undistorted) feet.push_back(mean + along * (q - mean).dot(along));
    cv::fisheye::distortPoints(feet, back, k, d);
    for (std::size_t i = 0; i < in.size(); ++i) {
      const double reference = std::hypot(in[i].x - back[i].x, in[i].y - back[i].y);
      all.push_back(reference);
      const double r = norm.to_normalized(Vec2(in[i].x, in[i].y)).norm();
      for (std::size_t b = 0; b < 3; ++b) {
        if (r < edges[b] || r >= edges[b + 1]) continue;
        division_sq[b] += division[i] * division[i];
        reference_sq[b] += reference * reference;
        ++counts[b];
      }
    }
  }
  ReferenceStraightness out;
  if (all.empty()) return out;
  double sum_sq = 0.0;
  for (double a : all) sum_sq += a * a;
  out.overall.rms_px = std::sqrt(sum_sq / static_cast<double>(all.size()));
  const auto p95 = all.begin() + static_cast<std::ptrdiff_t>(0.95 * static_cast<double>(all.size() - 1));
  std::nth_element(all.begin(), p95, all.end());
  out.overall.p95_px = *p95;
  for (std::size_t b = 0; b < 3; ++b) {
    StraightnessBand band{edges[b], edges[b + 1], counts[b], 0.0, 0.0};
    if (counts[b] > 0) {
      band.division_rms_px = std::sqrt(division_sq[b] / counts[b]);
      band.reference_rms_px = std::sqrt(reference_sq[b] / counts[b]);
    }
    out.bands.push_back(band);
  }
  return out;
}

}  // namespace divcam::calib
