#include "spacing_change.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "divcam/model/propagation.hpp"
#include "divcam/model/rail_distance.hpp"
#include "divcam/rails/rail_meter.hpp"
#include "horizon.hpp"
#include "thin_heads.hpp"

namespace divcam::rails {
namespace {

// The steps of the central differences, in standard deviations of a line.
constexpr double kStep = 0.05;
// The narrowest image of a rail head (pixels) the far transversal reaches.
constexpr double kResolvedHeadPx = 1.0;

// Eq. 28 on the four points where `transversal` crosses `lines` (Eq. 21, 27): points of one
// line, whose cross-ratio rail_distance takes as it takes the circle centers.
std::optional<double> spacing_on(const model::Vec3& transversal, const std::array<model::Vec3, 4>& lines,
                                 double gauge_m) {
  std::array<model::Vec3, 4> at;
  for (std::size_t k = 0; k < 4; ++k) at[k] = transversal.cross(lines[k]);
  const model::RailDistance d = model::rail_distance(at, gauge_m);
  if (!d.ok()) return std::nullopt;
  return d.distance;
}

}  // namespace

double SpacingChange::spread_m() const {
  if (!std::isfinite(change_m)) return std::numeric_limits<double>::infinity();
  const double noise = std::isfinite(sigma_m) ? sigma_m : 0.0;
  return std::sqrt(std::max(change_m * change_m - noise * noise, 0.0) / 12.0);
}

std::optional<SpacingChange> spacing_change(std::span<const Rail> rails, const std::array<int, 4>& order,
                                            const model::Normalization& normalization, double alpha, double gauge_m,
                                            double roll_deg) {
  // Depth below the horizon: the scene-plane rows turned by the roll, counted down the image.
  const model::Vec2 down = horizon(roll_deg).down;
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
  if (!(farthest < nearest)) return std::nullopt;  // also a rail without points
  const auto transversal = [&](double depth) { return model::Vec3(down.x(), down.y(), -depth); };
  // Not beyond where a track's heads image narrower than kResolvedHeadPx: farther out a
  // head is not resolved, and a small error of the lens or of a line's direction moves the
  // spacing there by metres. A track's width along the transversals changes linearly with
  // depth.
  const double least = kResolvedHeadPx * gauge_m / kHeadWidthM / normalization.pixels_per_unit();
  for (std::size_t first = 0; first < 4; first += 2) {
    const auto width = [&](double depth) {
      const model::Vec3 t = transversal(depth), a = t.cross(lines[first]), b = t.cross(lines[first + 1]);
      return (a.head<2>() / a.z() - b.head<2>() / b.z()).norm();
    };
    const double at_near = width(nearest), at_far = width(farthest);
    if (!(at_near > least)) return std::nullopt;  // the whole stretch too far
    if (at_far < least) farthest = nearest + (farthest - nearest) * (at_near - least) / (at_near - at_far);
  }
  const model::Vec3 near_line = transversal(nearest), far_line = transversal(farthest);
  const auto change = [&](const std::array<model::Vec3, 4>& l) -> std::optional<double> {
    const std::optional<double> at_near = spacing_on(near_line, l, gauge_m), at_far = spacing_on(far_line, l, gauge_m);
    if (!at_near || !at_far) return std::nullopt;
    return *at_far - *at_near;
  };
  // Eq. 28 fails on a transversal where the four lines cross or change order between the
  // two: no spacing there, the tracks anything but parallel.
  const std::optional<double> change_m = change(lines);
  if (!change_m) return SpacingChange{std::numeric_limits<double>::quiet_NaN(), 0.0};
  const std::optional<double> variance = model::first_order_variance(lines, covariances, kStep, change);
  return SpacingChange{*change_m, variance ? std::sqrt(*variance) : std::numeric_limits<double>::quiet_NaN()};
}

}  // namespace divcam::rails
