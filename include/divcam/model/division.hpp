// The one-parameter division undistortion model (paper, Sec. 3.1 and 4.1).
//
// undistort: x (distorted, sensor) -> xi (undistorted, scene plane), Eq. 3
// distort:   xi -> x, the closed-form inverse, Eq. 6
//
// Both maps have a domain. undistort is singular where 1 + alpha |x|^2 = 0, i.e. on the
// circle C_alpha (Sec. 4.7) for alpha < 0; distort needs 1/4 - alpha |xi|^2 >= 0, i.e.
// |xi|^2 <= 1/(4 alpha) for alpha > 0. Out-of-domain input returns std::nullopt: never a
// NaN, never a silently clamped value.
#pragma once

#include <cstdint>
#include <optional>
#include <span>

#include "divcam/model/types.hpp"

namespace divcam::model {

class DivisionModel {
 public:
  // Throws divcam::Error for a non-finite alpha.
  explicit DivisionModel(double alpha = 0.0);

  double alpha() const { return alpha_; }

  // Eq. 3: xi = x / (1 + alpha |x|^2).
  std::optional<Vec2> undistort(const Vec2& x) const;
  // Eq. 6: x = xi / (1/2 + sqrt(1/4 - alpha |xi|^2)).
  std::optional<Vec2> distort(const Vec2& xi) const;

  // The radial factors behind Eq. 3 and Eq. 6, as functions of the squared radius:
  // xi = x * undistort_factor(|x|^2), x = xi * distort_factor(|xi|^2).
  std::optional<double> undistort_factor(double x_squared) const;
  std::optional<double> distort_factor(double xi_squared) const;

  // True where Eq. 3 is one-to-one, so that distort(undistort(x)) == x: inside C_alpha
  // for alpha < 0 (1 + alpha |x|^2 > 0), and up to the fold |x|^2 = 1/alpha of
  // |x| / (1 + alpha |x|^2) for alpha > 0. Outside, Eq. 6 returns the other preimage.
  bool undistort_is_invertible_at(const Vec2& x) const;

  // Batches: out[i] is written where valid[i] is 1, and left untouched otherwise.
  // Returns the number of valid points. All spans must have the same size.
  std::size_t undistort(std::span<const Vec2> x, std::span<Vec2> xi, std::span<std::uint8_t> valid) const;
  std::size_t distort(std::span<const Vec2> xi, std::span<Vec2> x, std::span<std::uint8_t> valid) const;

 private:
  double alpha_;
};

}  // namespace divcam::model
