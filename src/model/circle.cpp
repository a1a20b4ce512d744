#include "divcam/model/circle.hpp"

#include <cmath>
#include <string>

#include "divcam/core/error.hpp"
#include "divcam/model/homogeneous.hpp"

namespace divcam::model {

Vec3 circle_center_of_line(const Vec3& line, double alpha) {
  // Eq. 7: p = -(a, b)/c; Eq. 9: m = p/(2 alpha) = (a, b)/(-2 alpha c).
  return {line.x(), line.y(), -2.0 * alpha * line.z()};
}

Vec3 line_of_circle_center(const Vec3& center, double alpha) {
  if (!(alpha != 0.0) || !std::isfinite(alpha)) {
    throw Error("a circle center determines its scene line (Eq. 10) only for a finite alpha != 0, got " +
                std::to_string(alpha));
  }
  // Eq. 10: <m, xi> = 1/(2 alpha)  <=>  <n, xi> - s/(2 alpha) = 0.
  return {center.x(), center.y(), -center.z() / (2.0 * alpha)};
}

std::optional<double> radius_squared(const Vec3& center, double alpha) {
  if (!(center.z() != 0.0) || !(alpha != 0.0)) return std::nullopt;
  const Vec2 m = center.head<2>() / center.z();
  const double r2 = m.squaredNorm() - 1.0 / alpha;  // Eq. 9
  if (!std::isfinite(r2)) return std::nullopt;
  return r2;
}

std::optional<Circle> circle_of_center(const Vec3& center, double alpha) {
  const auto r2 = radius_squared(center, alpha);
  if (!r2) return std::nullopt;
  return Circle{center.head<2>() / center.z(), *r2};
}

std::optional<double> signed_distance_to_distorted_line(const Vec3& line, double alpha, const Vec2& x) {
  if (!line.allFinite() || !x.allFinite() || line.isZero(0.0)) return std::nullopt;
  // P(x) = A x^2 + <B, x> + C with A = alpha c, B = (a, b), C = c (Eq. 7 with Eq. 13).
  const double a = alpha * line.z();
  const Vec2 b = line.head<2>();
  const double power = line.dot(undistort_homogeneous(x, alpha));
  // B^2 - 4AC = 4 A^2 r^2 (Eq. 9): zero or negative for point or imaginary circles.
  const double discriminant = b.squaredNorm() - 4.0 * a * line.z();
  if (!(discriminant > 0.0)) return std::nullopt;
  // |grad P| = 2|A| |x - m| and sqrt(B^2 - 4AC) = 2|A| r, so this is sign(A)(|x - m| - r)
  // without forming m, which is far away for nearly straight arcs.
  const double gradient = (2.0 * a * x + b).norm();
  return 2.0 * power / (gradient + std::sqrt(discriminant));
}

std::optional<double> alpha_vote(const Circle& circle) {
  const double power_of_origin = circle.center.squaredNorm() - circle.radius_squared;  // Sec. 4.2
  const double vote = 1.0 / power_of_origin;
  if (!std::isfinite(vote)) return std::nullopt;
  return vote;
}

std::optional<Circle> c_alpha(double alpha) {
  if (!(alpha != 0.0) || !std::isfinite(alpha)) return std::nullopt;
  return Circle{Vec2::Zero(), 1.0 / std::abs(alpha)};  // Sec. 4.7
}

std::optional<std::array<Vec2, 2>> intersect(const Circle& a, const Circle& b) {
  if (!(a.radius_squared > 0.0) || !(b.radius_squared > 0.0)) return std::nullopt;
  const Vec2 delta = b.center - a.center;
  const double d2 = delta.squaredNorm();
  if (!(d2 > 0.0) || !std::isfinite(d2)) return std::nullopt;
  // Along the line of centers the chord sits at t from a's center; half its length is h.
  const double t = 0.5 * (a.radius_squared - b.radius_squared + d2) / d2;  // in units of |delta|
  const double h2 = a.radius_squared / d2 - t * t;                         // in units of |delta|^2
  if (!(h2 > 0.0)) return std::nullopt;
  const Vec2 foot = a.center + t * delta;
  const Vec2 across = std::sqrt(h2) * Vec2(-delta.y(), delta.x());
  return std::array<Vec2, 2>{foot + across, foot - across};
}

std::optional<double> c_alpha_defect(const Circle& circle, double alpha) {
  const auto boundary = c_alpha(alpha);
  if (!boundary) return std::nullopt;
  const auto points = intersect(circle, *boundary);
  if (!points) return std::nullopt;
  const Vec2& p = (*points)[0];
  if (alpha > 0.0) {
    // The radii of both circles at a crossing point are perpendicular iff they cross
    // orthogonally.
    const Vec2 to_center = circle.center - p;
    return std::abs(p.dot(to_center)) / (p.norm() * to_center.norm());
  }
  return ((*points)[0] + (*points)[1]).norm() / (2.0 * std::sqrt(boundary->radius_squared));
}

}  // namespace divcam::model
