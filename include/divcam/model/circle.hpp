// Scene lines and their distorted images, the circles of Sec. 4.2 (Eq. 7-10), and the
// circle C_alpha of Sec. 4.7.
//
// A scene line is the homogeneous vector l = (a, b, c): a xi + b eta + c = 0. Eq. 7
// writes it as <p, xi> = 1 with p = -(a, b)/c, and Eq. 9 puts the center of its distorted
// image at m = p/(2 alpha). That blows up for lines through or near the origin (c -> 0),
// which are exactly the nearly straight lines near the image center. The center is
// therefore kept homogeneous, (m, 1) ~ (n, s) with
//
//     (n, s) = (a, b, -2 alpha c),
//
// which stays finite: s = 0 is a line through the origin, undistorted as a whole, whose
// "center" is the point at infinity in the direction of its normal n. For alpha = 0 every
// center is at infinity and only the line l carries the geometry.
#pragma once

#include <array>
#include <optional>

#include "divcam/model/types.hpp"

namespace divcam::model {

// A circle C(m, r^2) with a finite center, as the paper writes it.
struct Circle {
  Vec2 center;
  double radius_squared;
};

// Eq. 7-9, homogeneous: the center (n, s) = (a, b, -2 alpha c) of the distorted image of
// the scene line l = (a, b, c).
Vec3 circle_center_of_line(const Vec3& line, double alpha);

// Eq. 10: the scene line <m, xi> = 1/(2 alpha) of the center (n, s), i.e.
// l = (n, -s/(2 alpha)). Throws divcam::Error for alpha == 0, where s carries no line.
Vec3 line_of_circle_center(const Vec3& center, double alpha);

// Eq. 9: r^2 = m^2 - 1/alpha of the distorted image of the line with center (n, s).
// std::nullopt where it is not a finite number: s == 0 (a line through the origin),
// alpha == 0, or a center so far away that r^2 overflows. May be negative for alpha > 0:
// the scene line then lies outside the image of the lens (Eq. 6's domain).
std::optional<double> radius_squared(const Vec3& center, double alpha);

// The circle C(m, r^2) of the center (n, s), where radius_squared() is finite.
std::optional<Circle> circle_of_center(const Vec3& center, double alpha);

// The signed Euclidean distance of the sensor point x to the distorted image of the scene
// line l, positive on the side where l . (x, 1 + alpha x^2) > 0. Evaluated as
// 2P / (|grad P| + sqrt(a^2 + b^2 - 4 alpha c^2)) for the circle polynomial
// P(x) = l . (x, 1 + alpha x^2) (Eq. 13 in Eq. 7), which is exact for circles and stays
// accurate when the center runs off to infinity (it becomes the distance to a line).
// std::nullopt when the image is not a real circle (r^2 <= 0) or l is zero / not finite.
std::optional<double> signed_distance_to_distorted_line(const Vec3& line, double alpha, const Vec2& x);

// Sec. 4.2: the alpha a circle votes for, 1/(m^2 - r^2). std::nullopt for circles through
// the origin (m^2 == r^2), which no finite alpha explains.
std::optional<double> alpha_vote(const Circle& circle);

// Sec. 4.7: C_alpha = C(0, 1/|alpha|); std::nullopt for alpha == 0.
std::optional<Circle> c_alpha(double alpha);

// The two points where two circles cross; std::nullopt if they do not cross in two
// distinct points (disjoint, nested, tangent or concentric).
std::optional<std::array<Vec2, 2>> intersect(const Circle& a, const Circle& b);

// Sec. 4.7: how far `circle` is from being a distorted line of alpha. A circle is one
// precisely when it meets C_alpha orthogonally (alpha > 0) or in antipodal points
// (alpha < 0). Returns, for alpha > 0, |cos| of the crossing angle; for alpha < 0,
// |p1 + p2| / (2 radius of C_alpha) for the crossing points p1, p2. Both are 0 exactly for
// distorted lines. std::nullopt if alpha == 0 or the circle does not cross C_alpha.
std::optional<double> c_alpha_defect(const Circle& circle, double alpha);

}  // namespace divcam::model
