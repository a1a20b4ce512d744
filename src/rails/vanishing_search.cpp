#include "vanishing_search.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "divcam/model/homogeneous.hpp"

namespace divcam::rails {

std::vector<model::Vec3> lines_through(const model::Vec3& vanishing, std::span<const RidgePoint> points,
                                       std::span<const model::Vec2> normalized, double alpha,
                                       const VanishingSearchOptions& options) {
  if (!near_image(vanishing)) return {};
  const model::Vec2 apex = vanishing.head<2>() / vanishing.z();
  const double bin = options.bin_deg * std::numbers::pi / 180.0;
  const int bins = static_cast<int>(std::ceil(std::numbers::pi / bin));
  const double min_cos = std::cos(options.max_angle_deg * std::numbers::pi / 180.0);
  std::vector<float> votes(static_cast<std::size_t>(bins), 0.0f);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const model::Vec2& x = normalized[i];
    const model::Vec3 xi = model::undistort_homogeneous(x, alpha);
    const model::Vec2 ray = xi.head<2>() / xi.z() - apex;
    if (!(ray.y() > 0.0)) continue;  // above the vanishing point: not the ground
    const double phi = std::atan2(ray.y(), ray.x());  // (0, pi)
    // The line through the vanishing point and the point, and its arc's normal there.
    model::Vec3 line(-ray.y(), ray.x(), 0.0);
    line.z() = -line.head<2>().dot(apex);
    const model::Vec2 arc_normal = line.head<2>() + 2.0 * alpha * line.z() * x;
    if (std::abs(arc_normal.dot(points[i].normal)) < min_cos * arc_normal.norm()) continue;
    votes[static_cast<std::size_t>(std::clamp(static_cast<int>(phi / bin), 0, bins - 1))] += 1.0f;
  }
  // [1 2 1] smoothing: a line's votes straddle a bin border.
  std::vector<float> smoothed(votes.size(), 0.0f);
  for (int b = 0; b < bins; ++b)
    smoothed[static_cast<std::size_t>(b)] = 0.5f * votes[static_cast<std::size_t>(b)] +
                                            0.25f * (votes[static_cast<std::size_t>(std::max(b - 1, 0))] +
                                                     votes[static_cast<std::size_t>(std::min(b + 1, bins - 1))]);
  std::vector<std::pair<float, int>> peaks;
  for (int b = 0; b < bins; ++b) {
    const float v = smoothed[static_cast<std::size_t>(b)];
    bool maximum = v * 2.0f >= options.min_votes;  // the [1 2 1] kernel halves a one-bin peak
    for (int d = -2; d <= 2 && maximum; ++d)
      if (d != 0 && b + d >= 0 && b + d < bins) {
        const float other = smoothed[static_cast<std::size_t>(b + d)];
        maximum = d < 0 ? v > other : v >= other;
      }
    if (maximum) peaks.emplace_back(v, b);
  }
  std::sort(peaks.begin(), peaks.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  if (static_cast<int>(peaks.size()) > options.max_lines) peaks.resize(static_cast<std::size_t>(options.max_lines));
  std::vector<model::Vec3> lines;
  for (const auto& [v, b] : peaks) {
    const double phi = (b + 0.5) * bin;
    model::Vec3 line(-std::sin(phi), std::cos(phi), 0.0);
    line.z() = -line.head<2>().dot(apex);
    lines.push_back(line);
  }
  return lines;
}

}  // namespace divcam::rails
