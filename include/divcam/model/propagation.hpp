// First-order propagation of uncertainty through a scalar function of four independent
// homogeneous 3-vectors (rail lines or circle centers, each with its 3x3 covariance).
#pragma once

#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>
#include <optional>

#include "divcam/model/types.hpp"

namespace divcam::model {

// The variance of f(x) to first order: along each covariance's principal axes v (variance
// lambda) the slope of f by central differences of +-step standard deviations, squared
// and weighted by lambda; the sum over the axes of all four vectors. f maps the four
// vectors to std::optional<double>; the result is std::nullopt where f is undefined at a
// step. A step of a small fraction of a standard deviation keeps the differences in the
// linear regime without drowning them in rounding.
template <class F>
std::optional<double> first_order_variance(const std::array<Vec3, 4>& x, const std::array<Mat3, 4>& covariances,
                                           double step, F&& f) {
  double variance = 0.0;
  for (std::size_t k = 0; k < 4; ++k) {
    const Eigen::SelfAdjointEigenSolver<Mat3> axes(covariances[k]);
    for (int j = 0; j < 3; ++j) {
      const double lambda = axes.eigenvalues()(j);
      if (!(lambda > 0.0)) continue;
      const Vec3 move = step * std::sqrt(lambda) * axes.eigenvectors().col(j);
      std::array<Vec3, 4> below = x, above = x;
      below[k] -= move;
      above[k] += move;
      const std::optional<double> low = f(below), high = f(above);
      if (!low || !high) return std::nullopt;
      variance += std::pow((*high - *low) / (2.0 * step), 2);
    }
  }
  return variance;
}

}  // namespace divcam::model
