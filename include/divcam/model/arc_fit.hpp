// The constrained arc fit: the distorted image of one scene line from edge points, with
// alpha known (paper, Eq. 29 and DESIGN "numerical notes").
//
// A free circle fit of a short, nearly straight arc is ill-posed: its center runs off to
// infinity along the normal. With alpha known the radius follows from the center (Eq. 9),
// and each edge point x gives one equation *linear* in the homogeneous center (n, s)
// (Eq. 29): s (x^2 + 1/alpha) = 2 <n, x>. With (n, s) = (a, b, -2 alpha c) (circle.hpp)
// and divided by -2 it says that the scene line passes through the undistorted point
// (Eq. 13 in Eq. 7):
//
//     a x + b y + c (1 + alpha x^2) = 0,
//
// which stays well-posed for s -> 0 (lines through the image center). The fit minimises
// sum_i w_i (P(x_i) / |grad P|)^2 over scene lines l, P(x) = l . (x, 1 + alpha x^2):
// to first order the weighted sum of squared geometric distances d_i of the points to the
// arc, because on the arc |grad P| = sqrt(a^2 + b^2 - 4 alpha c^2) (= 2|alpha c| r, Eq. 9).
// That is a generalised eigenproblem, Pratt's circle fit restricted to the circles of
// scene lines, solved through the SVD of the equations as in Chernov's SVD-based Pratt
// fit, so no center is ever divided out. For alpha = 0 it is exactly the orthogonal-regression
// line fit.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include "divcam/model/types.hpp"

namespace divcam::model {

struct ArcFit {
  Vec3 line;             // the scene line l = (a, b, c), unit length
  // First-order covariance of line, from the residuals (rank 2: a change of scale of a
  // homogeneous vector is no change, so there is no spread along it).
  Mat3 line_covariance;
  Vec3 center;           // the homogeneous circle center (n, s) = (a, b, -2 alpha c)
  Mat3 center_covariance;  // diag(1, 1, -2 alpha) line_covariance diag(1, 1, -2 alpha)
  // Signed geometric distance of every input point to the fitted arc, in input order
  // (signed_distance_to_distorted_line).
  std::vector<double> residuals;
  // sqrt(sum w_i d_i^2 / (N - 2)): the estimated noise of a point of unit weight, from
  // which the covariances are scaled.
  double sigma = 0.0;
};

// Fits the distorted image of a scene line to `points` (normalised sensor coordinates),
// with optional non-negative relative weights w_i (inverse variances; empty for all 1).
// Throws divcam::Error for fewer than 3 points, a weight count different from the point
// count, a negative or non-finite weight, a non-finite point or a non-finite alpha.
// Returns std::nullopt when the points do not determine an arc: fewer than two distinct
// points with positive weight, or a best fit that is no real circle (r^2 <= 0, a scene
// line outside the lens's field for alpha > 0).
std::optional<ArcFit> fit_arc(std::span<const Vec2> points, double alpha,
                              std::span<const double> weights = {});

}  // namespace divcam::model
