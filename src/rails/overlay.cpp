#include "divcam/rails/overlay.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <string>

namespace divcam::rails {
namespace {

const cv::Scalar kRailColours[4] = {{0, 200, 255}, {0, 255, 0}, {255, 160, 0}, {255, 0, 255}};
const cv::Scalar kCenterLineColour{0, 0, 255};
const cv::Scalar kOtherTrackColour{230, 230, 230};  // tracks found beside the measured pair
const cv::Scalar kBendColour{0, 0, 255};             // a rail that bends away (kCurved)

// The best-fit line through the homogeneous circle centers, in pixel coordinates:
// for x = k u + b (Eq. 1), L . (x, 1) = 0 becomes (k L1, k L2, L1 b1 + L2 b2 + L3).
model::Vec3 center_line_px(const std::vector<Rail>& rails, const model::Normalization& normalization) {
  Eigen::Matrix<double, Eigen::Dynamic, 3> stack(rails.size(), 3);
  for (std::size_t k = 0; k < rails.size(); ++k) stack.row(static_cast<Eigen::Index>(k)) = rails[k].center.normalized();
  Eigen::JacobiSVD<Eigen::Matrix<double, Eigen::Dynamic, 3>> svd(stack, Eigen::ComputeFullV);
  const model::Vec3 line = svd.matrixV().col(2);
  const model::Vec2 origin = normalization.to_normalized({0.0, 0.0});
  const double k = normalization.to_normalized({1.0, 0.0}).x() - origin.x();
  return {k * line.x(), k * line.y(), line.head<2>().dot(origin) + line.z()};
}

void draw_center_line(cv::Mat& out, const Measurement& m, const model::Normalization& normalization) {
  const model::Vec3 line = center_line_px(m.rails, normalization);
  const double scale = line.head<2>().norm();
  if (!(scale > 0.0)) return;
  const model::Vec2 normal = line.head<2>() / scale;
  const model::Vec2 middle(0.5 * (out.cols - 1), 0.5 * (out.rows - 1));
  const double offset = normal.dot(middle) + line.z() / scale;
  const model::Vec2 foot = middle - offset * normal;  // nearest point of the line
  const model::Vec2 along(-normal.y(), normal.x());
  const double reach = 4.0 * (out.cols + out.rows);
  cv::Point a(cvRound(foot.x() - reach * along.x()), cvRound(foot.y() - reach * along.y()));
  cv::Point b(cvRound(foot.x() + reach * along.x()), cvRound(foot.y() + reach * along.y()));
  if (std::abs(offset) < 1e6 && cv::clipLine(out.size(), a, b)) {
    cv::line(out, a, b, kCenterLineColour, 2, cv::LINE_AA);
    return;
  }
  // Far away: an arrow from the middle towards the line, with its distance.
  const model::Vec2 towards = (foot - middle).normalized();
  const model::Vec2 tip = middle + 0.45 * std::min(out.cols, out.rows) * towards;
  cv::arrowedLine(out, {cvRound(middle.x()), cvRound(middle.y())}, {cvRound(tip.x()), cvRound(tip.y())},
                  kCenterLineColour, 2, cv::LINE_AA, 0, 0.05);
  char text[96];
  std::snprintf(text, sizeof text, "center line %.0f px away", std::abs(offset));
  cv::putText(out, text, {cvRound(tip.x()) - 60, cvRound(tip.y()) + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
              kCenterLineColour, 1, cv::LINE_AA);
}

}  // namespace

cv::Mat draw_overlay(const cv::Mat& frame, const Measurement& m, const model::Normalization& normalization,
                     double alpha) {
  cv::Mat out;
  if (frame.channels() == 1)
    cv::cvtColor(frame, out, cv::COLOR_GRAY2BGR);
  else
    out = frame.clone();
  for (const Rail& rail : m.other_rails)
    cv::polylines(out, arc_polyline(rail, normalization, alpha, 0.25, 96), false, kOtherTrackColour, 1, cv::LINE_AA);
  for (std::size_t k = 0; k < m.rails.size(); ++k) {
    const Rail& rail = m.rails[k];
    const cv::Scalar& colour = kRailColours[k % 4];
    for (const model::Vec2& p : rail.points_px) cv::circle(out, {cvRound(p.x()), cvRound(p.y())}, 1, colour, cv::FILLED);
    cv::polylines(out, arc_polyline(rail, normalization, alpha, 0.25, 96), false, colour, 1, cv::LINE_AA);
  }
  if (m.rails.size() >= 2) draw_center_line(out, m, normalization);
  for (const Bend& bend : m.bends) {
    cv::polylines(out, arc_polyline(bend.rail, normalization, alpha, 0.0, 96), false, kBendColour, 1, cv::LINE_AA);
    cv::line(out, bend.from_px, bend.to_px, kBendColour, 3, cv::LINE_AA);
  }
  char text[160];
  if (m.ok)
    std::snprintf(text, sizeof text, "d = %.4f +- %.4f m  (q = %.4f, alpha = %.4f)%s", m.distance_m, m.sigma_m, m.q,
                  alpha, m.curve_ahead ? ", curve ahead: straight parts" : "");
  else
    std::snprintf(text, sizeof text, "no distance: %s", flag_text(m.flags).c_str());
  // Scaled to the frame: the caption and one line per pair of neighbouring tracks.
  const double scale = std::clamp(out.cols / 1600.0, 0.4, 0.8);
  const int step = cvRound(40 * scale);
  auto caption = [&](const char* line, int row) {
    cv::putText(out, line, {12, row}, cv::FONT_HERSHEY_SIMPLEX, scale, {0, 0, 0}, 4, cv::LINE_AA);
    cv::putText(out, line, {12, row}, cv::FONT_HERSHEY_SIMPLEX, scale, {255, 255, 255}, 1, cv::LINE_AA);
  };
  caption(text, step);
  for (std::size_t k = 0; k < m.pairs.size(); ++k) {
    const PairMeasurement& p = m.pairs[k];
    const char* mark = static_cast<int>(k) == m.measured_pair ? "*" : " ";
    if (p.ok)
      std::snprintf(text, sizeof text, "%s tracks %d-%d: %.3f +- %.3f m", mark, p.left_track, p.right_track,
                    p.distance_m, p.sigma_m);
    else
      std::snprintf(text, sizeof text, "%s tracks %d-%d: %s", mark, p.left_track, p.right_track,
                    flag_names(p.flags).empty() ? "-" : flag_names(p.flags).front().c_str());
    caption(text, step * static_cast<int>(k + 2));
  }
  return out;
}

}  // namespace divcam::rails
