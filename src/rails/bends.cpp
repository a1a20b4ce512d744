#include "bends.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "divcam/rails/rail_meter.hpp"

namespace divcam::rails {
namespace {

// The head's continuation runs within 30 degrees of the rail's direction (|ridge normal .
// rail direction| <= sin 30 deg; the normal is the image's, the direction the scene
// plane's, near enough alike for the test): sleepers and the rungs of a fence, across it,
// are not it.
constexpr double kMaxTurnSin = 0.5;
// sin 15 deg: the rails of a track beside the camera's, seen from a cab, rise more steeply.
constexpr double kMinRise = 0.26;
// The course is the line through the last points followed within this distance.
constexpr double kCourseWindowPx = 40.0;

// The rail's point nearest the camera: the largest row, and its column.
double lowest_row(const Rail& rail, double& column) {
  double row = -1.0;
  for (const model::Vec2& p : rail.points_px)
    if (p.y() > row) {
      row = p.y();
      column = p.x();
    }
  return row;
}

}  // namespace

Continuation continuation(const Rail& rail, std::span<const RidgePoint> ridges, std::span<const model::Vec3> scene,
                          const model::Normalization& normalization, double alpha, double step_tolerance_px) {
  Continuation result;
  const double scale = rail.line.head<2>().norm();
  if (!(scale > 0.0)) return result;
  const model::Vec2 normal = rail.line.head<2>() / scale;
  const model::Vec2 along(-normal.y(), normal.x());
  // A rail runs up the frame towards its vanishing point; a line across it (the top of a
  // wall, a platform's far edge, a row of sleepers) has no far end to go on from.
  if (std::abs(along.y()) < kMinRise) return result;
  const auto [low, high] = arc_range(rail, normalization, alpha);
  // Rows grow downwards: the far end is where the line runs up the frame.
  const double direction = along.y() < 0.0 ? 1.0 : -1.0;
  const double far_end = direction > 0.0 ? high : low;
  const double px = normalization.pixels_per_unit();
  const double length_px = (high - low) * px;

  std::vector<std::pair<double, double>> beyond;  // (s, e): along past the far end, off the line
  for (std::size_t i = 0; i < ridges.size(); ++i) {
    if (std::abs(ridges[i].normal.dot(along)) > kMaxTurnSin) continue;
    const model::Vec3& xi = scene[i];
    if (!(xi.z() > 0.0)) continue;
    const model::Vec2 p = xi.head<2>() / xi.z();
    const double s = direction * (along.dot(p) - far_end) * px;
    if (s > 0.0 && s <= length_px) beyond.emplace_back(s, (normal.dot(p) + rail.line.z() / scale) * px);
  }
  std::sort(beyond.begin(), beyond.end());

  // Follow from the far end, on the line, predicting each point from the course of the
  // last ones followed (a least-squares line of e over s).
  std::vector<std::pair<double, double>> followed{{0.0, 0.0}};
  double slope = 0.0;
  for (const auto& [s, e] : beyond) {
    const auto [last_s, last_e] = followed.back();
    if (s - last_s > kMaxGapPx) break;
    if (std::abs(e - (last_e + slope * (s - last_s))) > step_tolerance_px) continue;
    followed.emplace_back(s, e);
    double n = 0, ss = 0, se = 0, sss = 0, sse = 0;
    for (auto it = followed.rbegin(); it != followed.rend() && s - it->first <= kCourseWindowPx; ++it) {
      n += 1;
      ss += it->first;
      se += it->second;
      sss += it->first * it->first;
      sse += it->first * it->second;
    }
    const double spread = sss - ss * ss / n;
    if (n >= 3 && spread > 0.0) slope = (sse - ss * se / n) / spread;
  }
  const auto [s, e] = followed.back();
  result.length_px = s;
  // Facing the far end, direction * along, the right-hand side is -direction * normal.
  result.offset_px = -direction * e;
  const model::Vec2 foot = -rail.line.z() / scale * normal;
  result.start = foot + far_end * along;
  result.end = foot + (far_end + direction * s / px) * along + e / px * normal;
  return result;
}

bool enters_bottom_middle(const Rail& rail, const model::Normalization& normalization) {
  double column = 0.0;
  const double row = lowest_row(rail, column);
  const double width = normalization.width();
  return row >= 0.9 * normalization.height() && column >= 0.3 * width && column <= 0.7 * width;
}

bool on_lower_half(const Rail& rail, const model::Normalization& normalization) {
  double column = 0.0;
  return lowest_row(rail, column) >= 0.5 * normalization.height();
}

bool bends_away(const Continuation& continuation, double off_line_px) {
  return continuation.length_px >= kMinBendLengthPx && std::abs(continuation.offset_px) > off_line_px;
}

}  // namespace divcam::rails
