#include "divcam/calib/report.hpp"

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "divcam/model/iterated.hpp"
#include "divcam/model/normalization.hpp"

namespace divcam::calib {
namespace {

const cv::Scalar kTagColour(255, 160, 0);
const cv::Scalar kArcColour(255, 0, 255);

// Green below 0.1 px, yellow below 0.3 px, red beyond; grey for rejected points.
cv::Scalar residual_colour(double residual, bool inlier) {
  if (!inlier) return {128, 128, 128};
  const double a = std::abs(residual);
  if (a < 0.1) return {0, 200, 0};
  if (a < 0.3) return {0, 220, 255};
  return {0, 0, 255};
}

cv::Point to_point(const Vec2& p) { return {cvRound(p.x() * 16), cvRound(p.y() * 16)}; }  // 4-bit shift

// Points of the fitted scene line <u, xi> + e = 0 spanning the line's edge points.
std::vector<Vec2> scene_points(const EdgeLine& line, const LineFit& fit,
                               const model::IteratedDivisionModel& lens, const model::Normalization& norm) {
  const Vec2 u(std::cos(fit.theta), std::sin(fit.theta));
  const Vec2 along(-u.y(), u.x());
  double lo = 1e9, hi = -1e9;
  for (const Vec2& p : line.points) {
    if (const auto xi = lens.undistort(norm.to_normalized(p))) {
      lo = std::min(lo, xi->dot(along));
      hi = std::max(hi, xi->dot(along));
    }
  }
  std::vector<Vec2> out;
  if (!(hi > lo)) return out;
  for (int k = 0; k <= 64; ++k) out.push_back(-fit.e * u + (lo + (hi - lo) * k / 64.0) * along);
  return out;
}

void draw_points(cv::Mat& picture, const BoardCalibration& result, int frame_index, double scale) {
  for (std::size_t l = 0; l < result.lines.size(); ++l) {
    const EdgeLine& line = result.lines[l];
    if (line.frame != frame_index) continue;
    const LineFit& fit = result.fit.lines[l];
    for (std::size_t i = 0; i < line.points.size(); ++i) {
      cv::circle(picture, to_point(scale * line.points[i]), scale < 1.0 ? 12 : 16,
                 residual_colour(fit.residuals_px[i], fit.inlier[i]), -1, cv::LINE_8, 4);
    }
  }
}

cv::Mat view_grid(const std::vector<ReportView>& views, const BoardCalibration& result, int width) {
  constexpr int kColumns = 6;
  const cv::Size cell = views.front().thumbnail.size();
  const int rows = (static_cast<int>(views.size()) + kColumns - 1) / kColumns;
  cv::Mat grid(rows * (cell.height + 18), width, CV_8UC3, cv::Scalar(32, 32, 32));
  for (std::size_t k = 0; k < views.size(); ++k) {
    cv::Mat tile;
    cv::cvtColor(views[k].thumbnail, tile, cv::COLOR_GRAY2BGR);
    draw_points(tile, result, views[k].frame_index, kViewScale);
    const int x = static_cast<int>(k % kColumns) * (width / kColumns);
    const int y = static_cast<int>(k / kColumns) * (cell.height + 18);
    const cv::Rect into(x, y, std::min(tile.cols, width - x), tile.rows);
    tile(cv::Rect(0, 0, into.width, into.height)).copyTo(grid(into));
    int lines = 0;
    for (const auto& line : result.lines) lines += line.frame == views[k].frame_index;
    cv::putText(grid, "frame " + std::to_string(views[k].frame_index) + ": " + std::to_string(lines) + " lines",
                {x + 4, y + cell.height + 13}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {255, 255, 255}, 1, cv::LINE_AA);
  }
  return grid;
}

}  // namespace

cv::Mat render_report(const cv::Mat& grey, int frame_index, const BoardCalibration& result,
                      const std::vector<FrameObservation>& frames, const std::vector<ReportView>& views,
                      const std::string& refusal) {
  const LensParams& lensp = result.fit.lens;
  const model::IteratedDivisionModel lens({lensp.alpha, lensp.alpha2});
  const model::Normalization norm(grey.cols, grey.rows, lensp.center_px);

  cv::Mat left;
  cv::cvtColor(grey, left, cv::COLOR_GRAY2BGR);
  for (const auto& frame : frames) {
    if (frame.index != frame_index) continue;
    for (const auto& tag : frame.tags) {
      for (int k = 0; k < 4; ++k) {
        cv::line(left, to_point(tag.corners[static_cast<std::size_t>(k)]),
                 to_point(tag.corners[static_cast<std::size_t>((k + 1) % 4)]), kTagColour, 1, cv::LINE_AA, 4);
      }
      const Vec2 c = tag.center();
      cv::putText(left, std::to_string(tag.id), {cvRound(c.x()) - 8, cvRound(c.y()) + 5}, cv::FONT_HERSHEY_SIMPLEX,
                  0.4, kTagColour, 1, cv::LINE_AA);
    }
  }

  // The undistorted view at the scale that keeps the whole frame visible.
  double scale = 1.0;
  for (const Vec2& corner : {Vec2(0, 0), Vec2(grey.cols - 1.0, grey.rows - 1.0), Vec2(0, grey.rows - 1.0),
                             Vec2(grey.cols - 1.0, 0)}) {
    const Vec2 x = norm.to_normalized(corner);
    if (const auto xi = lens.undistort(x)) scale = std::max(scale, xi->norm() / x.norm());
  }
  cv::Mat map(grey.size(), CV_32FC2, cv::Scalar(-1, -1));
  for (int v = 0; v < grey.rows; ++v) {
    auto* row = map.ptr<cv::Vec2f>(v);
    for (int u = 0; u < grey.cols; ++u) {
      if (const auto x = lens.distort(scale * norm.to_normalized(Vec2(u, v)))) {
        const Vec2 p = norm.to_pixel(*x);
        row[u] = cv::Vec2f(static_cast<float>(p.x()), static_cast<float>(p.y()));
      }
    }
  }
  cv::Mat straight;
  cv::remap(grey, straight, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  cv::Mat right;
  cv::cvtColor(straight, right, cv::COLOR_GRAY2BGR);

  for (std::size_t l = 0; l < result.lines.size(); ++l) {
    const EdgeLine& line = result.lines[l];
    if (line.frame != frame_index) continue;
    const LineFit& fit = result.fit.lines[l];
    std::vector<cv::Point> arc;
    std::vector<cv::Point> chord;
    for (const Vec2& xi : scene_points(line, fit, lens, norm)) {
      if (const auto x = lens.distort(xi)) arc.push_back(to_point(norm.to_pixel(*x)));
      chord.push_back(to_point(norm.to_pixel(xi / scale)));
    }
    cv::polylines(left, arc, false, kArcColour, 1, cv::LINE_AA, 4);
    if (chord.size() >= 2) cv::line(right, chord.front(), chord.back(), kArcColour, 1, cv::LINE_AA, 4);
  }
  draw_points(left, result, frame_index, 1.0);

  const int band = refusal.empty() ? 56 : 78;
  cv::Mat report(grey.rows + band, 2 * grey.cols, CV_8UC3, cv::Scalar(32, 32, 32));
  left.copyTo(report(cv::Rect(0, 0, grey.cols, grey.rows)));
  right.copyTo(report(cv::Rect(grey.cols, 0, grey.cols, grey.rows)));
  const Calibration& c = result.calibration;
  char line1[256];
  char line2[256];
  std::snprintf(line1, sizeof line1, "alpha = %.5f +- %.5f   c = %.4f   alpha_hat = %.5f   center = (%.2f, %.2f) px   %s",
                c.alpha, c.alpha_sigma, c.c, c.alpha_hat, c.center_px.x(), c.center_px.y(), c.board.c_str());
  std::snprintf(line2, sizeof line2,
                "straightness before: rms %.3f px, p95 %.3f px   after: rms %.3f px, p95 %.3f px   "
                "%d lines, %d points, %d frame(s), coverage %.0f%%   points: green < 0.1 px, yellow < 0.3 px, red",
                result.before.rms_px, result.before.p95_px, result.after.rms_px, result.after.p95_px, c.lines,
                c.points, c.frames, 100.0 * c.coverage);
  const int top = refusal.empty() ? 0 : 22;
  if (!refusal.empty()) {
    cv::putText(report, "REFUSED: " + refusal, {10, grey.rows + 22}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {80, 80, 255}, 1,
                cv::LINE_AA);
  }
  cv::putText(report, line1, {10, grey.rows + top + 22}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {255, 255, 255}, 1,
              cv::LINE_AA);
  cv::putText(report, line2, {10, grey.rows + top + 44}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {255, 255, 255}, 1,
              cv::LINE_AA);
  if (views.size() < 2) return report;
  cv::Mat with_views;
  cv::vconcat(report, view_grid(views, result, report.cols), with_views);
  return with_views;
}

}  // namespace divcam::calib
