#include "center_hough.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "divcam/core/error.hpp"

namespace divcam::rails {
namespace {

// The largest |xi| of Eq. 3 over the sensor: r / (1 + alpha r^2) grows with r for
// alpha <= 0 and peaks at r = 1/sqrt(alpha) for alpha > 0.
double largest_undistorted_radius(double alpha, double sensor_radius) {
  if (alpha > 0.0 && 1.0 / std::sqrt(alpha) < sensor_radius) return 0.5 / std::sqrt(alpha);
  return sensor_radius / (1.0 + alpha * sensor_radius * sensor_radius);
}

}  // namespace

CenterHough::CenterHough(const model::Normalization& normalization, double alpha, const HoughOptions& options)
    : normalization_(normalization), alpha_(alpha), options_(options) {
  if (options.theta_bins < 8 || !(options.rho_bin_px > 0.0) || !(options.theta_window_deg >= 0.0) ||
      options.max_peaks < 1)
    throw Error("Hough options out of range: theta_bins >= 8, rho_bin_px > 0, theta_window_deg >= 0, max_peaks >= 1");
  const double sensor_radius =
      normalization.to_normalized({-0.5, -0.5}).norm();
  const double denominator = 1.0 + alpha * sensor_radius * sensor_radius;
  if (!(denominator > 0.05))
    throw Error("alpha = " + std::to_string(alpha) +
                " puts the image corners on or beyond the circle C_alpha (Sec. 4.7); "
                "rails can be measured for alpha > " +
                std::to_string(-0.95 / (sensor_radius * sensor_radius)));
  rho_max_ = largest_undistorted_radius(alpha, sensor_radius);
  rho_bin_ = options.rho_bin_px / normalization.pixels_per_unit();
  rho_bins_ = static_cast<int>(std::ceil(2.0 * rho_max_ / rho_bin_)) + 1;
}

std::vector<HoughPeak> CenterHough::peaks(std::span<const RidgePoint> points) {
  const int thetas = options_.theta_bins;
  const double theta_step = std::numbers::pi / thetas;
  const int window = static_cast<int>(std::lround(options_.theta_window_deg * std::numbers::pi / 180.0 / theta_step));
  accumulator_.assign(static_cast<std::size_t>(thetas) * rho_bins_, 0.0f);
  auto cell = [&](int t, int r) -> float& { return accumulator_[static_cast<std::size_t>(t) * rho_bins_ + r]; };

  for (const RidgePoint& point : points) {
    const model::Vec2 x = normalization_.to_normalized(point.pixel);
    const double x2 = x.squaredNorm();
    const double denominator = 1.0 + alpha_ * x2;
    if (denominator < 0.05) continue;  // too close to C_alpha to be a scene point
    const model::Vec2 xi = x / denominator;  // Eq. 3
    const double wx = point.normal.dot(x);
    // Eq. 32 in homogeneous form: the direction of the center's n.
    const model::Vec2 n = 2.0 * alpha_ * wx * x + (1.0 - alpha_ * x2) * point.normal;
    const double theta0 = std::atan2(n.y(), n.x());
    for (int k = -window; k <= window; ++k) {
      // theta and theta + pi are the same center direction: keep theta in [-pi/2, pi/2).
      double theta = theta0 + k * theta_step;
      while (theta >= 0.5 * std::numbers::pi) theta -= std::numbers::pi;
      while (theta < -0.5 * std::numbers::pi) theta += std::numbers::pi;
      // Every arc through x with center direction theta (Eq. 29) has this rho.
      const double rho = std::cos(theta) * xi.x() + std::sin(theta) * xi.y();
      const int t = std::min(thetas - 1, static_cast<int>((theta + 0.5 * std::numbers::pi) / theta_step));
      const int r = static_cast<int>(std::lround((rho + rho_max_) / rho_bin_));
      if (r >= 0 && r < rho_bins_) cell(t, r) += 1.0f;
    }
  }

  // 3x3 box smoothing: a line's votes straddle bin borders.
  smoothed_.assign(accumulator_.size(), 0.0f);
  auto smooth = [&](int t, int r) -> float& { return smoothed_[static_cast<std::size_t>(t) * rho_bins_ + r]; };
  for (int t = 0; t < thetas; ++t)
    for (int r = 0; r < rho_bins_; ++r) {
      float sum = 0.0f;
      for (int dt = -1; dt <= 1; ++dt)
        for (int dr = -1; dr <= 1; ++dr) {
          const int tt = t + dt, rr = r + dr;
          if (tt >= 0 && tt < thetas && rr >= 0 && rr < rho_bins_) sum += cell(tt, rr);
        }
      smooth(t, r) = sum / 9.0f;
    }

  std::vector<HoughPeak> found;
  const int radius = 2;
  for (int t = 0; t < thetas; ++t)
    for (int r = 0; r < rho_bins_; ++r) {
      const float value = smooth(t, r);
      if (value < options_.min_votes / 9.0) continue;
      bool is_max = true;
      for (int dt = -radius; dt <= radius && is_max; ++dt)
        for (int dr = -radius; dr <= radius; ++dr) {
          const int tt = t + dt, rr = r + dr;
          if ((dt || dr) && tt >= 0 && tt < thetas && rr >= 0 && rr < rho_bins_) {
            const float other = smooth(tt, rr);
            // Ties go to the first cell in scan order.
            if (other > value || (other == value && (dt < 0 || (dt == 0 && dr < 0)))) {
              is_max = false;
              break;
            }
          }
        }
      if (!is_max) continue;
      const double theta = -0.5 * std::numbers::pi + (t + 0.5) * theta_step;
      const double rho = r * rho_bin_ - rho_max_;
      found.push_back({{std::cos(theta), std::sin(theta), -rho}, 9.0 * value});
    }
  std::sort(found.begin(), found.end(), [](const HoughPeak& a, const HoughPeak& b) { return a.votes > b.votes; });
  if (found.size() > static_cast<std::size_t>(options_.max_peaks)) found.resize(static_cast<std::size_t>(options_.max_peaks));
  return found;
}

}  // namespace divcam::rails
