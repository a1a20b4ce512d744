#include "rail_fit.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "divcam/core/autocorrelation.hpp"
#include "divcam/core/error.hpp"
#include "divcam/core/median.hpp"
#include "divcam/model/circle.hpp"
#include "moment_fit.hpp"

namespace divcam::rails {

RailFitter::RailFitter(const model::Normalization& normalization, double alpha, const RailFitOptions& options)
    : normalization_(normalization), alpha_(alpha), options_(options) {
  if (!(options.gate_px > 0.0) || !(options.final_gate_px > 0.0) || !(options.max_angle_deg > 0.0) ||
      options.min_points < 3 || options.iterations < 1 || !(options.center_bias_px >= 0.0) ||
      !(options.min_points_per_px >= 0.0))
    throw Error("rail fit options out of range: gates and max_angle_deg > 0, min_points >= 3, iterations >= 1, "
                "center_bias_px >= 0, min_points_per_px >= 0");
}

void RailFitter::normalize(std::span<const RidgePoint> points, std::vector<model::Vec2>& out) const {
  out.clear();
  for (const RidgePoint& p : points) out.push_back(normalization_.to_normalized(p.pixel));
}

std::vector<model::Vec2> RailFitter::normalize(std::span<const RidgePoint> points) const {
  std::vector<model::Vec2> x;
  normalize(points, x);
  return x;
}

std::optional<Rail> RailFitter::refine(const model::Vec3& seed, std::span<const RidgePoint> points,
                                       std::span<const model::Vec2> normalized) {
  Rail rail;
  if (!refine(seed, points, normalized, rail)) return std::nullopt;
  return rail;
}

bool RailFitter::refine(const model::Vec3& seed, std::span<const RidgePoint> points,
                        std::span<const model::Vec2> normalized, Rail& rail) {
  const double pixels = normalization_.pixels_per_unit();
  const double min_cos = std::cos(options_.max_angle_deg * std::numbers::pi / 180.0);
  model::Vec3 line = seed / seed.head<2>().norm();

  // Whether point i's normal agrees with the arc's and it lies within `gate_px`.
  auto near = [&](std::size_t i, double gate_px) {
    const model::Vec2& x = normalized[i];
    const auto distance = model::signed_distance_to_distorted_line(line, alpha_, x);
    if (!distance || std::abs(*distance) * pixels > gate_px) return false;
    const model::Vec2 arc_normal = line.head<2>() + 2.0 * alpha_ * line.z() * x;
    return std::abs(arc_normal.dot(points[i].normal)) >= min_cos * arc_normal.norm();
  };

  nearby_.clear();
  for (std::size_t i = 0; i < points.size(); ++i)
    if (near(i, 2.0 * options_.gate_px)) nearby_.push_back(static_cast<int>(i));

  std::optional<MomentFit> fit;
  for (int iteration = 0; iteration < options_.iterations; ++iteration) {
    // The gate shrinks from the seed's band to the final band, never widens with a bad fit.
    const double gate = std::max(options_.final_gate_px,
                                 options_.gate_px + (options_.final_gate_px - options_.gate_px) * iteration /
                                                        std::max(options_.iterations - 1, 1));
    inliers_.clear();
    for (const int i : nearby_)
      if (near(static_cast<std::size_t>(i), gate)) inliers_.push_back(i);
    if (static_cast<int>(inliers_.size()) < options_.min_points) return false;
    x_.clear();
    for (const int i : inliers_) x_.push_back(normalized[static_cast<std::size_t>(i)]);
    fit = fit_arc_moments(x_, alpha_);
    if (!fit) return false;
    line = fit->line;
  }

  // The fit's covariance assumes independent points; the residuals in order along the
  // rail say how many they are worth.
  const model::Vec2 direction(-line.y(), line.x());
  along_.clear();
  for (const model::Vec2& x : x_)
    along_.emplace_back(direction.dot(x), model::signed_distance_to_distorted_line(line, alpha_, x).value_or(0.0));
  std::sort(along_.begin(), along_.end());
  const std::size_t n = along_.size();
  ordered_.clear();
  for (const auto& [t, r] : along_) ordered_.push_back(r);
  const double inflation = integrated_autocorrelation_time(ordered_);

  rail.line = line;
  const double bias = options_.center_bias_px / pixels;
  rail.line_covariance =
      inflation * fit->line_covariance + bias * bias * fit->shift_gradient * fit->shift_gradient.transpose();
  rail.center = fit->center;
  const Eigen::DiagonalMatrix<double, 3> to_center(1.0, 1.0, -2.0 * alpha_);  // (n, s) from l, Eq. 9
  rail.center_covariance = to_center * rail.line_covariance * to_center;
  rail.effective_points = static_cast<double>(n) / inflation;
  rail.rms_px = fit->rms * pixels;
  // The chord between the extreme points along the line's direction.
  const model::Vec2 along(-line.y(), line.x());
  int first = inliers_.front(), last = inliers_.front();
  rail.points_px.clear();
  rail.widths_px.clear();
  for (const int i : inliers_) {
    const auto& p = points[static_cast<std::size_t>(i)];
    rail.points_px.push_back(p.pixel);
    rail.widths_px.push_back(p.width_px);
    const double t = along.dot(normalized[static_cast<std::size_t>(i)]);
    if (t < along.dot(normalized[static_cast<std::size_t>(first)])) first = i;
    if (t > along.dot(normalized[static_cast<std::size_t>(last)])) last = i;
  }
  rail.extent_px = (points[static_cast<std::size_t>(last)].pixel - points[static_cast<std::size_t>(first)].pixel).norm();
  if (rail.extent_px < options_.min_extent_px ||
      static_cast<double>(rail.points_px.size()) < options_.min_points_per_px * rail.extent_px)
    return false;
  widths_.assign(rail.widths_px.begin(), rail.widths_px.end());
  rail.width_px = upper_median(widths_);
  return true;
}

bool stronger(const Rail& a, const Rail& b) {
  if (a.polarity != b.polarity) return a.polarity == Polarity::bright;
  return a.points_px.size() > b.points_px.size();
}

}  // namespace divcam::rails
