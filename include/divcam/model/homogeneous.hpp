// The division model in homogeneous coordinates (paper, Sec. 4.4-4.5).
//
// Eq. 13: (xi, 1) ~ (x, 1 + alpha x^2) and (x, 1) ~ (xi, 1/2 + sqrt(1/4 - alpha xi^2)):
// undistortion and distortion are dehomogenisations, so a caller can carry points at
// infinity (the image of C_alpha for alpha < 0) without dividing by zero.
// Eq. 14: (xi, 1) ~ M_alpha (x, 1, x^2), the lifting of Barreto and Daniilidis.
// Eq. 16: F_ab = M_b^T F M_a, the radial fundamental matrix between two distorted views.
#pragma once

#include <optional>

#include "divcam/model/types.hpp"

namespace divcam::model {

// Eq. 13, left: the undistorted point (xi, 1) as the homogeneous vector (x, 1 + alpha x^2).
// Defined everywhere; its last entry is 0 exactly on C_alpha.
Vec3 undistort_homogeneous(const Vec2& x, double alpha);

// Eq. 13, right: the distorted point (x, 1) as (xi, 1/2 + sqrt(1/4 - alpha xi^2));
// std::nullopt where the square root is undefined (alpha xi^2 > 1/4) or xi is not finite.
std::optional<Vec3> distort_homogeneous(const Vec2& xi, double alpha);

// Eq. 14: the lifted point (x, y, 1, x^2 + y^2).
Vec4 lift(const Vec2& x);

// Eq. 14: M_alpha = [1 0 0 0; 0 1 0 0; 0 0 1 alpha], so that M_alpha lift(x) is Eq. 13.
Mat34 lifting_matrix(double alpha);

// Eq. 16: F_ab = M_b^T F M_a for the fundamental matrix F of the undistorted views
// ((eta, 1)^T F (xi, 1) = 0, Eq. 15), alpha the first and beta the second view's
// distortion. lift(y)^T F_ab lift(x) = 0 for distorted correspondences x <-> y.
Mat4 radial_fundamental(const Mat3& fundamental, double alpha, double beta);

}  // namespace divcam::model
