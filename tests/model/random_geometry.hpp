// Seeded random geometry for the model's property tests.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>

#include "divcam/model/types.hpp"

namespace divcam::model::testing {

class RandomGeometry {
 public:
  explicit RandomGeometry(std::uint64_t seed) : rng_(seed) {}

  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  double normal(double sigma = 1.0) { return std::normal_distribution<double>(0.0, sigma)(rng_); }

  // A distortion parameter with |alpha| in [min_abs, max_abs] and a random sign.
  double alpha(double min_abs = 0.02, double max_abs = 0.9) {
    const double magnitude = uniform(min_abs, max_abs);
    return uniform(0.0, 1.0) < 0.5 ? -magnitude : magnitude;
  }

  Vec2 unit_vector() {
    const double angle = uniform(0.0, 2.0 * std::numbers::pi);
    return {std::cos(angle), std::sin(angle)};
  }

  Vec2 point_in_disk(double radius) {
    return std::sqrt(uniform(0.0, 1.0)) * radius * unit_vector();
  }

  // A homogeneous scene line (a, b, c), a^2 + b^2 = 1, at distance `distance` from the
  // origin, with a random overall scale and sign (homogeneous vectors have no scale).
  Vec3 scene_line(double distance) {
    const Vec2 normal = unit_vector();
    const double scale = uniform(0.2, 5.0) * (uniform(0.0, 1.0) < 0.5 ? -1.0 : 1.0);
    return scale * Vec3(normal.x(), normal.y(), -distance);
  }

  // A well-conditioned random homography of the plane.
  Mat3 homography() {
    Mat3 h;
    for (;;) {
      h = Mat3::Identity();
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) h(r, c) += normal(0.4);
      const Eigen::JacobiSVD<Mat3> svd(h);
      if (svd.singularValues()(2) > 0.1 * svd.singularValues()(0)) return h;
    }
  }

  Mat3 rotation() {
    const Eigen::Quaterniond q(normal(), normal(), normal(), normal());
    return q.normalized().toRotationMatrix();
  }

  // A symmetric positive definite 3x3 matrix with eigenvalues in [lo, hi].
  Mat3 covariance(double lo, double hi) {
    const Mat3 r = rotation();
    return r * Vec3(uniform(lo, hi), uniform(lo, hi), uniform(lo, hi)).asDiagonal() * r.transpose();
  }

  std::mt19937_64& engine() { return rng_; }

 private:
  std::mt19937_64 rng_;
};

// A point of the scene line l at signed arc length t from its foot point nearest the origin.
inline Vec2 point_on_line(const Vec3& line, double t) {
  const Vec2 n = line.head<2>();
  const Vec2 foot = -line.z() * n / n.squaredNorm();
  return foot + t * Vec2(-n.y(), n.x()).normalized();
}

// The angle between two homogeneous vectors as points of the projective plane.
inline double projective_angle(const Vec3& a, const Vec3& b) {
  return std::asin(std::min(1.0, a.normalized().cross(b.normalized()).norm()));
}

}  // namespace divcam::model::testing
