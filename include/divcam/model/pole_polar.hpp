// Poles and polars with respect to a circle (paper, Sec. 4.8, Eq. 18-20), homogeneous so
// that points at infinity and lines through the center need no special case.
#pragma once

#include <optional>

#include "divcam/model/circle.hpp"
#include "divcam/model/types.hpp"

namespace divcam::model {

// The symmetric matrix of the circle K = C(m, r^2): (x, 1)^T Q (x, 1) = |x - m|^2 - r^2.
Mat3 circle_conic(const Circle& k);

// Eq. 18: the polar of the homogeneous point p with respect to K, the line of all l with
// <p - m, l - m> = r^2; homogeneous Q p. The polar of the center is the line at infinity.
Vec3 polar(const Vec3& point, const Circle& k);

// Eq. 18 solved for p: the pole of the homogeneous line with respect to K, Q^-1 line up to
// scale; at infinity for lines through the center. std::nullopt unless r^2 > 0.
std::optional<Vec3> pole(const Vec3& line, const Circle& k);

// Eq. 19-20: the pole with respect to C_alpha of the scene line whose distorted image has
// the homogeneous center (n, s) is p = sign(alpha) 2m, homogeneous (sign(alpha) 2n, s).
// Throws divcam::Error for alpha == 0, where C_alpha does not exist.
Vec3 pole_of_scene_line(const Vec3& center, double alpha);

}  // namespace divcam::model
