// The constrained arc fit: the distorted image of one scene line from edge points, with
// alpha known (paper, Eq. 29 and DESIGN "numerical notes").
//
// A free circle fit of a short, nearly straight arc is ill-posed: its centre runs off to
// infinity along the normal. With alpha known the radius follows from the centre (Eq. 9),
// and each edge point x gives one equation *linear* in the homogeneous centre (n, s)
// (Eq. 29): s (x^2 + 1/alpha) = 2 <n, x>. Multiplied by -alpha/2 and with
// (n, s) = (a, b, -2 alpha c) (circle.hpp) it is the undistorted scene line through the
// undistorted point (Eq. 13 in Eq. 7):
//
//     a x + b y + c (1 + alpha x^2) = 0,
//
// which stays well-posed for s -> 0 (lines through the image centre) and is the ordinary
// homogeneous line fit for alpha = 0. The fit solves it in total least squares by SVD,
// then repeats with each equation scaled so that its residual is the point's geometric
// distance to the arc (signed_distance_to_distorted_line), i.e. it minimises
// sum_i w_i d_i^2 over the scene lines.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include "divcam/model/types.hpp"

namespace divcam::model {

struct ArcFit {
  Vec3 line;             // the scene line l = (a, b, c), unit length
  Mat3 line_covariance;  // first-order covariance of line (rank 2: no spread along it)
  Vec3 centre;           // the homogeneous circle centre (n, s) = (a, b, -2 alpha c)
  Mat3 centre_covariance;  // diag(1, 1, -2 alpha) line_covariance diag(1, 1, -2 alpha)
  // Signed geometric distance of every input point to the fitted arc, in input order.
  std::vector<double> residuals;
  // sqrt(sum w_i d_i^2 / (N - 2)): the estimated noise of a point of unit weight, from
  // which the covariances are scaled.
  double sigma = 0.0;
};

struct ArcFitOptions {
  // Passes of the geometric reweighting after the first algebraic solution.
  int reweighting_passes = 3;
};

// Fits the distorted image of a scene line to `points` (normalised sensor coordinates),
// with optional non-negative relative weights w_i (inverse variances; empty for all 1).
// Throws divcam::Error for fewer than 3 points, a weight count different from the point
// count, a negative or non-finite weight, a non-finite point or a non-finite alpha.
// Returns std::nullopt when the points do not determine an arc: fewer than two distinct
// points with positive weight, or a best fit that is no real circle (r^2 <= 0, a scene
// line outside the lens's field for alpha > 0).
std::optional<ArcFit> fit_arc(std::span<const Vec2> points, double alpha,
                              std::span<const double> weights = {}, const ArcFitOptions& options = {});

}  // namespace divcam::model
