#include "divcam/model/pole_polar.hpp"

#include <cmath>
#include <string>

#include "divcam/core/error.hpp"

namespace divcam::model {

Mat3 circle_conic(const Circle& k) {
  Mat3 q = Mat3::Identity();
  q.block<2, 1>(0, 2) = -k.center;
  q.block<1, 2>(2, 0) = -k.center.transpose();
  q(2, 2) = k.center.squaredNorm() - k.radius_squared;
  return q;
}

Vec3 polar(const Vec3& point, const Circle& k) {
  // For p = (p, 1): Q p = (p - m, -<p - m, m> - r^2), the line of Eq. 18.
  return circle_conic(k) * point;
}

std::optional<Vec3> pole(const Vec3& line, const Circle& k) {
  if (!(k.radius_squared > 0.0)) return std::nullopt;
  // -r^2 Q^-1 = [m m^T - r^2 I, m; m^T, 1] (Schur complement of Q's identity block is
  // -r^2): the pole of (n, c) is (m (<n, m> + c) - r^2 n, <n, m> + c), Eq. 18 solved for p.
  const Vec2 n = line.head<2>();
  const double offset = n.dot(k.center) + line.z();
  Vec3 p;
  p.head<2>() = k.center * offset - k.radius_squared * n;
  p.z() = offset;
  return p;
}

Vec3 pole_of_scene_line(const Vec3& center, double alpha) {
  if (!(alpha != 0.0) || !std::isfinite(alpha)) {
    throw Error("the pole with respect to C_alpha (Eq. 20) needs a finite alpha != 0, got " +
                std::to_string(alpha));
  }
  const double sign = alpha > 0.0 ? 1.0 : -1.0;
  return {sign * 2.0 * center.x(), sign * 2.0 * center.y(), center.z()};  // Eq. 20
}

}  // namespace divcam::model
