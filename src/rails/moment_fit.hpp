// The constrained arc fit of Eq. 29 from the 3x3 moment matrix of its equations.
//
// model::fit_arc solves Eq. 29 through the SVD of the N x 3 equation matrix A, which
// needs heap memory for every fit. Here A^T A = V S^2 V^T is accumulated point by point
// and decomposed as a fixed-size 3x3 matrix, which gives the same V and S and hence the
// same constrained solution (Pratt's fit restricted to circles of scene lines) and the
// same first-order covariance, with no allocation: the rail meter fits every rail of
// every frame it measures this way. The squared singular values cost half the precision, which is far
// below the noise (in normalised units a rail point's noise is ~1e-4, its relative
// spread S_min / S_max then ~1e-4, against ~1e-8 of the double precision left).
#pragma once

#include <optional>
#include <span>

#include "divcam/model/types.hpp"

namespace divcam::rails {

struct MomentFit {
  model::Vec3 line;  // unit scene line l = (a, b, c) with |(a, b)| = 1
  model::Mat3 line_covariance;
  model::Vec3 center;  // (n, s) = (a, b, -2 alpha c), Eq. 9
  model::Mat3 center_covariance;
  // d line / d shift: how the line moves when every point moves by the same distance
  // (input units) along the arc's normal, to first order; for a bias the points share.
  model::Vec3 shift_gradient = model::Vec3::Zero();
  double rms = 0.0;    // root mean square distance of the points to the arc (input units)
  double sigma = 0.0;  // sqrt(sum d_i^2 / (N - 2)), the noise the covariances assume
};

// Eq. 29 for the points x (normalised sensor coordinates, Eq. 1), unit weights.
// std::nullopt for fewer than 3 points, points that leave the line undetermined, a best
// fit that is no real circle, or the line at infinity.
std::optional<MomentFit> fit_arc_moments(std::span<const model::Vec2> x, double alpha);

}  // namespace divcam::rails
