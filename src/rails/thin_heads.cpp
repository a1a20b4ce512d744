#include "thin_heads.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "divcam/model/homogeneous.hpp"
#include "divcam/model/rail_distance.hpp"
#include "moment_fit.hpp"

namespace divcam::rails {

std::optional<double> ThinHeads::sigma_m(std::span<const Rail> rails, const std::array<int, 4>& order,
                                         const model::Normalization& normalization, double alpha, double gauge_m) {
  std::array<const Rail*, 4> rail{};
  for (std::size_t k = 0; k < 4; ++k) rail[k] = &rails[static_cast<std::size_t>(order[k])];
  const model::Vec3 vanishing = rail[0]->line.cross(rail[3]->line);
  if (!(std::abs(vanishing.z()) > 0.0)) return std::nullopt;
  // On the camera's side of every rail.
  const model::Vec3 ahead = vanishing / vanishing.z() + model::Vec3(0.0, 1.0, 0.0);
  const double pixels = normalization.pixels_per_unit();
  std::array<model::Vec3, 4> lines, moved;
  for (std::size_t k = 0; k < 4; ++k) {
    const model::Vec3& line = rail[k]->line;
    const model::Vec3& partner = rail[k ^ 1]->line;  // the other rail of its track
    const double outwards = line.dot(ahead) > 0.0 ? -1.0 : 1.0;
    x_.clear();
    shifted_.clear();
    for (const model::Vec2& p : rail[k]->points_px) {
      const model::Vec2 point = normalization.to_normalized(p);
      const model::Vec3 xi = model::undistort_homogeneous(point, alpha);
      if (!(xi.z() > 0.0)) continue;
      // The track's width at the point, in distorted pixels: its distance to the partner's
      // line in the undistorted image, times the lens's scale 1 + alpha |x|^2 across the
      // rail (xi.z(), which cancels the division of xi).
      const double track_px = std::abs(partner.dot(xi)) / partner.head<2>().norm() * pixels;
      const double head_px = std::max(kHeadWidthM / gauge_m * track_px, 1.0);
      const model::Vec2 normal = line.head<2>() + 2.0 * alpha * line.z() * point;  // of the arc (Eq. 8)
      x_.push_back(point);
      shifted_.push_back(point + outwards * kCenterOffsetPx2 / head_px / pixels * normal.normalized());
    }
    const auto fit = fit_arc_moments(x_, alpha), moved_fit = fit_arc_moments(shifted_, alpha);
    if (!fit || !moved_fit) return std::nullopt;
    lines[k] = fit->line;
    moved[k] = moved_fit->line.dot(fit->line) >= 0.0 ? moved_fit->line : model::Vec3(-moved_fit->line);
  }
  const model::RailDistance d = model::rail_distance(lines, gauge_m);
  if (!d.ok()) return std::nullopt;
  double variance = 0.0;
  for (std::size_t k = 0; k < 4; ++k) {
    std::array<model::Vec3, 4> one = lines;
    one[k] = moved[k];
    const model::RailDistance dk = model::rail_distance(one, gauge_m);
    if (!dk.ok()) return std::nullopt;
    variance += (dk.distance - d.distance) * (dk.distance - d.distance);
  }
  return std::sqrt(variance);
}

}  // namespace divcam::rails
