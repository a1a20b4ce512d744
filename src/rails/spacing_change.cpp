#include "spacing_change.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "divcam/model/cross_ratio.hpp"
#include "divcam/model/propagation.hpp"
#include "divcam/rails/rail_meter.hpp"

namespace divcam::rails {
namespace {

// The steps of the central differences, in standard deviations of a line.
constexpr double kStep = 0.05;

// Eq. 28 on the four points where `transversal` crosses `lines` (Eq. 21, 27).
std::optional<double> spacing_on(const model::Vec3& transversal, const std::array<model::Vec3, 4>& lines,
                                 double gauge_m) {
  std::array<model::Vec3, 4> at;
  for (std::size_t k = 0; k < 4; ++k) at[k] = transversal.cross(lines[k]);
  const std::optional<model::CrossRatio> q = model::cross_ratio(at[0], at[3], at[2], at[1]);
  if (!q || !(q->value > 0.0)) return std::nullopt;
  return std::sqrt(q->value) * gauge_m;
}

}  // namespace

double SpacingChange::spread_m() const {
  return std::sqrt(std::max(change_m * change_m - sigma_m * sigma_m, 0.0) / 12.0);
}

std::optional<SpacingChange> spacing_change(std::span<const Rail> rails, const std::array<int, 4>& order,
                                            const model::Normalization& normalization, double alpha, double gauge_m,
                                            double roll_deg) {
  // Depth below the horizon: the scene-plane rows turned by the roll, counted down the image.
  const double roll = roll_deg * std::numbers::pi / 180.0;
  const model::Vec2 down(-std::sin(roll), std::cos(roll));
  // Each rail's stretch of depths; the transversals go through the ends of the stretch
  // all four share.
  double nearest = std::numeric_limits<double>::infinity(), farthest = -nearest;
  std::array<model::Vec3, 4> lines;
  std::array<model::Mat3, 4> covariances;
  for (std::size_t k = 0; k < 4; ++k) {
    const Rail& rail = rails[static_cast<std::size_t>(order[k])];
    lines[k] = rail.line;
    covariances[k] = rail.line_covariance;
    const auto [low, high] = scene_range(rail, down, normalization, alpha);
    nearest = std::min(nearest, high);
    farthest = std::max(farthest, low);
  }
  if (!(farthest < nearest)) return std::nullopt;  // NaN and no points too
  const model::Vec3 near_line(down.x(), down.y(), -nearest), far_line(down.x(), down.y(), -farthest);
  const auto change = [&](const std::array<model::Vec3, 4>& l) -> std::optional<double> {
    const std::optional<double> at_near = spacing_on(near_line, l, gauge_m), at_far = spacing_on(far_line, l, gauge_m);
    if (!at_near || !at_far) return std::nullopt;
    return *at_far - *at_near;
  };
  const std::optional<double> change_m = change(lines);
  if (!change_m) return std::nullopt;
  const std::optional<double> variance = model::first_order_variance(lines, covariances, kStep, change);
  if (!variance) return std::nullopt;
  return SpacingChange{*change_m, std::sqrt(*variance)};
}

}  // namespace divcam::rails
