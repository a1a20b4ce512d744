#include "divcam/model/homogeneous.hpp"

#include <cmath>

namespace divcam::model {

Vec3 undistort_homogeneous(const Vec2& x, double alpha) {
  return {x.x(), x.y(), 1.0 + alpha * x.squaredNorm()};  // Eq. 13, left
}

std::optional<Vec3> distort_homogeneous(const Vec2& xi, double alpha) {
  const double radicand = 0.25 - alpha * xi.squaredNorm();  // Eq. 13, right
  if (!xi.allFinite() || !(radicand >= 0.0)) return std::nullopt;
  return Vec3(xi.x(), xi.y(), 0.5 + std::sqrt(radicand));
}

Vec4 lift(const Vec2& x) {
  return {x.x(), x.y(), 1.0, x.squaredNorm()};  // Eq. 14
}

Mat34 lifting_matrix(double alpha) {
  Mat34 m = Mat34::Zero();  // Eq. 14
  m(0, 0) = 1.0;
  m(1, 1) = 1.0;
  m(2, 2) = 1.0;
  m(2, 3) = alpha;
  return m;
}

Mat4 radial_fundamental(const Mat3& fundamental, double alpha, double beta) {
  return lifting_matrix(beta).transpose() * fundamental * lifting_matrix(alpha);  // Eq. 16
}

}  // namespace divcam::model
