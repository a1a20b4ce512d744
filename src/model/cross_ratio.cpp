#include "divcam/model/cross_ratio.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>

namespace divcam::model {
namespace {

// Below this a determinant of unit vectors (the sine of their projective angle) counts
// as zero: the two points coincide.
constexpr double kCoincident = 1e-13;

}  // namespace

std::optional<CrossRatio> cross_ratio(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const std::array<const Vec3*, 4> input{&a, &b, &c, &d};
  Eigen::Matrix<double, 4, 3> unit;
  for (int k = 0; k < 4; ++k) {
    const Vec3& v = *input[k];
    const double norm = v.norm();
    if (!v.allFinite() || !(norm > 0.0) || !std::isfinite(norm)) return std::nullopt;
    unit.row(k) = v.transpose() / norm;
  }
  const Eigen::JacobiSVD<Eigen::Matrix<double, 4, 3>> svd(unit, Eigen::ComputeFullV);
  const Vec3 sigma = svd.singularValues();
  if (!(sigma(1) > kCoincident * sigma(0))) return std::nullopt;  // all four one point
  const Vec3 o = svd.matrixV().col(2);

  // Eq. 21 on the unit vectors: |u v o| = (u x v) . o.
  const auto det = [&o](const Vec3& u, const Vec3& v) { return u.cross(v).dot(o); };
  const Vec3 ua = unit.row(0), ub = unit.row(1), uc = unit.row(2), ud = unit.row(3);
  const double d1 = det(ua, ud), d2 = det(uc, ub);
  if (!(std::abs(d1) > kCoincident) || !(std::abs(d2) > kCoincident)) return std::nullopt;

  CrossRatio result;
  result.value = det(ua, uc) * det(ud, ub) / (d1 * d2);  // Eq. 21
  result.collinearity = sigma(2) / sigma(0);
  result.line = o;

  // Gradient of Eq. 21 on the raw inputs, using d|u v o|/du = v x o, d|u v o|/dv = o x u.
  const double n1 = a.cross(c).dot(o), n2 = d.cross(b).dot(o);
  const double e1 = a.cross(d).dot(o), e2 = c.cross(b).dot(o);
  const double q = result.value, den = e1 * e2;
  result.gradient[0] = (c.cross(o) * n2) / den - q * d.cross(o) / e1;
  result.gradient[1] = (n1 * o.cross(d)) / den - q * o.cross(c) / e2;
  result.gradient[2] = (o.cross(a) * n2) / den - q * b.cross(o) / e2;
  result.gradient[3] = (n1 * b.cross(o)) / den - q * o.cross(a) / e1;
  return result;
}

std::optional<CrossRatio> cross_ratio(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  return cross_ratio(a.homogeneous().eval(), b.homogeneous().eval(), c.homogeneous().eval(),
                     d.homogeneous().eval());
}

}  // namespace divcam::model
