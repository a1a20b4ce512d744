#include "divcam/rails/rail_fit.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "divcam/core/error.hpp"
#include "divcam/model/arc_fit.hpp"
#include "divcam/model/circle.hpp"
#include "divcam/model/homogeneous.hpp"

namespace divcam::rails {
namespace {

// The constrained fit of Eq. 29 (model::fit_arc), its line scaled to |(a, b)| = 1.
std::optional<model::ArcFit> fit_scene_line(std::span<const model::Vec2> x, double alpha) {
  auto fit = model::fit_arc(x, alpha);
  if (!fit) return std::nullopt;
  const double scale = fit->line.head<2>().norm();
  if (!(scale > 0.0)) return std::nullopt;  // the line at infinity: no rail
  fit->line /= scale;
  fit->line_covariance /= scale * scale;
  fit->centre /= scale;
  fit->centre_covariance /= scale * scale;
  return fit;
}

}  // namespace

RailFitter::RailFitter(const model::Normalization& normalization, double alpha, const RailFitOptions& options)
    : normalization_(normalization), alpha_(alpha), options_(options) {
  if (!(options.gate_px > 0.0) || !(options.final_gate_px > 0.0) || !(options.max_angle_deg > 0.0) ||
      options.min_points < 3 || options.iterations < 1)
    throw Error("rail fit options out of range: gates and max_angle_deg > 0, min_points >= 3, iterations >= 1");
}

std::vector<model::Vec2> RailFitter::normalize(std::span<const RidgePoint> points) const {
  std::vector<model::Vec2> x;
  x.reserve(points.size());
  for (const RidgePoint& p : points) x.push_back(normalization_.to_normalized(p.pixel));
  return x;
}

std::optional<Rail> RailFitter::refine(const model::Vec3& seed, std::span<const RidgePoint> points,
                                       std::span<const model::Vec2> normalized) const {
  const double pixels = normalization_.pixels_per_unit();
  const double min_cos = std::cos(options_.max_angle_deg * std::numbers::pi / 180.0);
  model::Vec3 line = seed / seed.head<2>().norm();

  // Points whose normal agrees with the arc's and that lie within `gate_px`.
  auto gather = [&](std::span<const int> from, double gate_px, std::vector<int>& out) {
    out.clear();
    for (const int i : from) {
      const model::Vec2& x = normalized[static_cast<std::size_t>(i)];
      const auto distance = model::signed_distance_to_distorted_line(line, alpha_, x);
      if (!distance || std::abs(*distance) * pixels > gate_px) continue;
      const model::Vec2 arc_normal = line.head<2>() + 2.0 * alpha_ * line.z() * x;
      if (std::abs(arc_normal.dot(points[static_cast<std::size_t>(i)].normal)) < min_cos * arc_normal.norm()) continue;
      out.push_back(i);
    }
  };

  std::vector<int> all(points.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  std::vector<int> nearby, inliers;
  gather(all, 2.0 * options_.gate_px, nearby);

  std::vector<model::Vec2> x;
  std::optional<model::ArcFit> fit;
  for (int iteration = 0; iteration < options_.iterations; ++iteration) {
    // The gate shrinks from the seed's band to the final band, never widens with a bad fit.
    const double gate = std::max(options_.final_gate_px,
                                 options_.gate_px + (options_.final_gate_px - options_.gate_px) * iteration /
                                                        std::max(options_.iterations - 1, 1));
    gather(nearby, gate, inliers);
    if (static_cast<int>(inliers.size()) < options_.min_points) return std::nullopt;
    x.clear();
    for (const int i : inliers) x.push_back(normalized[static_cast<std::size_t>(i)]);
    fit = fit_scene_line(x, alpha_);
    if (!fit) return std::nullopt;
    line = fit->line;
  }

  Rail rail;
  rail.line = line;
  rail.line_covariance = fit->line_covariance;
  rail.centre = fit->centre;
  rail.centre_covariance = fit->centre_covariance;
  double sum = 0.0;
  for (const double r : fit->residuals) sum += r * r;
  rail.rms_px = std::sqrt(sum / static_cast<double>(fit->residuals.size())) * pixels;
  // The chord between the extreme points along the line's direction.
  const model::Vec2 along(-line.y(), line.x());
  int first = inliers.front(), last = inliers.front();
  std::vector<float> widths;
  for (const int i : inliers) {
    const auto& p = points[static_cast<std::size_t>(i)];
    rail.points_px.push_back(p.pixel);
    widths.push_back(p.width_px);
    const double t = along.dot(normalized[static_cast<std::size_t>(i)]);
    if (t < along.dot(normalized[static_cast<std::size_t>(first)])) first = i;
    if (t > along.dot(normalized[static_cast<std::size_t>(last)])) last = i;
  }
  rail.extent_px = (points[static_cast<std::size_t>(last)].pixel - points[static_cast<std::size_t>(first)].pixel).norm();
  if (rail.extent_px < options_.min_extent_px) return std::nullopt;
  std::nth_element(widths.begin(), widths.begin() + widths.size() / 2, widths.end());
  rail.width_px = widths[widths.size() / 2];
  return rail;
}

}  // namespace divcam::rails
