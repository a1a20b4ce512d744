// The higher-order undistortion model built by iterating the division model (paper,
// Sec. 4.12, Eq. 34-37). It stays analytically invertible: the inverse runs the stages'
// closed-form inverses (Eq. 6) backwards.
#pragma once

#include <optional>
#include <vector>

#include "divcam/model/division.hpp"
#include "divcam/model/types.hpp"

namespace divcam::model {

class IteratedDivisionModel {
 public:
  // alpha_1, ..., alpha_n; no parameters is the identity. Throws divcam::Error for a
  // non-finite alpha.
  explicit IteratedDivisionModel(const std::vector<double>& alphas);

  std::vector<double> alphas() const;

  // Eq. 34: x_0 = x, x_k = x_{k-1} / (1 + alpha_k x_{k-1}^2), xi = x_n. std::nullopt if
  // any stage hits its singularity (C_alpha_k for alpha_k < 0).
  std::optional<Vec2> undistort(const Vec2& x) const;
  // Eq. 35: x_n = xi, x_{k-1} = x_k / (1/2 + sqrt(1/4 - alpha_k x_k^2)), x = x_0.
  // std::nullopt if any stage leaves Eq. 6's domain.
  std::optional<Vec2> distort(const Vec2& xi) const;

  // True where every stage of Eq. 34 is one-to-one at its input, so that
  // distort(undistort(x)) == x (DivisionModel::undistort_is_invertible_at per stage).
  bool undistort_is_invertible_at(const Vec2& x) const;

 private:
  std::vector<DivisionModel> stages_;
};

// Eq. 36-37: the classical radial coefficients a second-order iterated model matches,
// 1 / (1 + k1 x^2 + k2 x^4) up to the x^6 term.
struct RadialCoefficients {
  double k1;
  double k2;
};
RadialCoefficients second_order_radial_coefficients(double alpha1, double alpha2);

}  // namespace divcam::model
