#include "divcam/calib/opencv_reference.hpp"

#include <map>
#include <opencv2/calib3d.hpp>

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

}  // namespace divcam::calib
