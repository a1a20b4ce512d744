// Homographies from points and from lines, and c from Zhang's constraints (Eq. 2),
// on exact synthetic planes seen by random cameras.
#include "divcam/calib/homography.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

namespace divcam::calib {
namespace {

// H = diag(c, c, 1) [r1 r2 t] of a plane turned by random angles at distance ~3.
Mat3 plane_homography(double c, std::mt19937& rng, double tilt = 0.5) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Mat3 r = (Eigen::AngleAxisd(tilt * u(rng), Vec3::UnitX()) * Eigen::AngleAxisd(tilt * u(rng), Vec3::UnitY()) *
                  Eigen::AngleAxisd(3.0 * u(rng), Vec3::UnitZ()))
                     .toRotationMatrix();
  const Vec3 t(0.3 * u(rng), 0.3 * u(rng), 3.0 + u(rng));
  Mat3 rt;
  rt << r.col(0), r.col(1), t;
  return Eigen::Vector3d(c, c, 1.0).asDiagonal() * rt;
}

double projective_distance(const Mat3& a, const Mat3& b) {
  const Mat3 an = a / a.norm();
  const Mat3 bn = b / b.norm();
  return std::min((an - bn).norm(), (an + bn).norm());
}

TEST(Homography, FromFourAndManyPoints) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (int trial = 0; trial < 20; ++trial) {
    const Mat3 h = plane_homography(1.2, rng);
    for (int n : {4, 30}) {
      std::vector<Vec2> from, to;
      for (int i = 0; i < n; ++i) {
        from.emplace_back(u(rng), u(rng));
        to.push_back((h * from.back().homogeneous()).hnormalized());
      }
      const auto fit = homography_from_points(from, to);
      ASSERT_TRUE(fit.has_value()) << n << " points";
      EXPECT_LT(projective_distance(*fit, h), 1e-8);
    }
  }
}

TEST(Homography, FromLinesMapsLinesByTheInverseTranspose) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Mat3 h = plane_homography(1.2, rng);
    std::vector<Vec3> from, to;
    for (int i = 0; i < 12; ++i) {
      from.emplace_back(u(rng), u(rng), u(rng));
      to.push_back(h.inverse().transpose() * from.back());
    }
    const auto fit = homography_from_lines(from, to);
    ASSERT_TRUE(fit.has_value());
    EXPECT_LT(projective_distance(*fit, h), 1e-8);
  }
}

TEST(Homography, DegeneratePointsGiveNothing) {
  const std::vector<Vec2> line{{0, 0}, {1, 1}, {2, 2}, {3, 3}};
  EXPECT_FALSE(homography_from_points(line, line).has_value());
  EXPECT_FALSE(homography_from_points(std::vector<Vec2>(3), std::vector<Vec2>(3)).has_value());
}

TEST(FocalLength, RecoversCFromTiltedPlanes_Eq2) {
  std::mt19937 rng(6);
  for (double c : {0.6, 1.2, 2.5}) {
    std::vector<Mat3> hs;
    for (int k = 0; k < 3; ++k) hs.push_back(plane_homography(c, rng) * (k + 1.0) * (k % 2 ? -1.0 : 1.0));
    const auto focal = focal_length_from_homographies(hs);
    ASSERT_TRUE(focal.has_value()) << c;
    EXPECT_NEAR(*focal, c, 1e-9 * c);
  }
}

TEST(FocalLength, FrontoParallelPlaneHidesC) {
  std::mt19937 rng(7);
  const std::vector<Mat3> hs{plane_homography(1.2, rng, 0.0)};
  EXPECT_FALSE(focal_length_from_homographies(hs).has_value());
}

}  // namespace
}  // namespace divcam::calib
