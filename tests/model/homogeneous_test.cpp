// Eq. 13 (homogeneous forms), Eq. 14 (lifting) and Eq. 16 (radial fundamental matrix).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "divcam/model/division.hpp"
#include "divcam/model/homogeneous.hpp"
#include "random_geometry.hpp"

namespace divcam::model {
namespace {

using testing::RandomGeometry;

TEST(Homogeneous, Eq13DehomogenisesToEq3AndEq6) {
  RandomGeometry random(13);
  for (int i = 0; i < 5000; ++i) {
    const DivisionModel lens(random.alpha(0.0, 0.9));
    const Vec2 x = random.point_in_disk(1.2);
    const auto xi = lens.undistort(x);
    if (xi) {
      EXPECT_LT((undistort_homogeneous(x, lens.alpha()).hnormalized() - *xi).norm(), 1e-14 * (1.0 + xi->norm()));
    }
    const Vec2 scene = random.point_in_disk(1.0);
    const auto distorted = lens.distort(scene);
    const auto h = distort_homogeneous(scene, lens.alpha());
    ASSERT_EQ(h.has_value(), distorted.has_value());
    if (h) {
      EXPECT_LT((h->hnormalized() - *distorted).norm(), 1e-15);
    }
  }
}

TEST(Homogeneous, Eq13PointsLieOnTheParaboloidAndTheQuadricOfFig2) {
  // Fig. 2-3: undistortion lifts x onto the paraboloid z = 1 + alpha x^2 and projects
  // centrally to (xi, 1); distortion lifts xi onto the quadric
  // (z - 1/2)^2 + alpha xi^2 = 1/4 (upper half, z >= 1/2) and projects to (x, 1).
  RandomGeometry random(130);
  for (int i = 0; i < 5000; ++i) {
    const DivisionModel lens(random.alpha(0.01, 0.9));
    const Vec2 x = random.point_in_disk(1.0);
    if (!lens.undistort_is_invertible_at(x)) continue;
    const Vec3 on_paraboloid = undistort_homogeneous(x, lens.alpha());
    const Vec2 xi = on_paraboloid.hnormalized();
    const Vec3 on_quadric = *distort_homogeneous(xi, lens.alpha());
    EXPECT_NEAR(std::pow(on_quadric.z() - 0.5, 2) + lens.alpha() * xi.squaredNorm(), 0.25, 1e-14);
    EXPECT_GE(on_quadric.z(), 0.5);
    EXPECT_LT(on_paraboloid.normalized().cross(xi.homogeneous().normalized()).norm(), 1e-14);
    EXPECT_LT(on_quadric.normalized().cross(x.homogeneous().normalized()).norm(), 1e-14);
    EXPECT_GT(on_quadric.z(), 0.0);  // in front: the same ray, not the opposite one
  }
}

TEST(Homogeneous, Eq13DistortHasTheDomainOfEq6) {
  EXPECT_FALSE(distort_homogeneous({0.6, 0.0}, 1.0).has_value());  // 1/4 - 0.36 < 0
  EXPECT_TRUE(distort_homogeneous({0.5, 0.0}, 1.0).has_value());
  EXPECT_FALSE(distort_homogeneous({NAN, 0.0}, -1.0).has_value());
  // Undistortion onto C_alpha gives a point at infinity rather than a division by zero.
  EXPECT_EQ(undistort_homogeneous({2.0, 0.0}, -0.25).z(), 0.0);
}

TEST(Homogeneous, Eq14LiftingMatrixTimesLiftedPointIsEq13) {
  RandomGeometry random(14);
  for (int i = 0; i < 1000; ++i) {
    const double alpha = random.alpha(0.0, 2.0);
    const Vec2 x = random.point_in_disk(2.0);
    EXPECT_LT((lifting_matrix(alpha) * lift(x) - undistort_homogeneous(x, alpha)).norm(), 1e-15);
    EXPECT_DOUBLE_EQ(lift(x)(3), x.squaredNorm());
  }
}

// The skew matrix of t: [t]_x v = t x v.
Mat3 skew(const Vec3& t) {
  Mat3 s;
  s << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  return s;
}

TEST(Homogeneous, Eq16RadialFundamentalMatrixHoldsForRandomTwoViewGeometry) {
  RandomGeometry random(16);
  int checked = 0;
  for (int scene = 0; scene < 100; ++scene) {
    // Camera 1 at the origin, camera 2 at -R^T t: X2 = R X1 + t. Eq. 2 with focal c.
    const Mat3 r = Eigen::AngleAxisd(random.uniform(-0.3, 0.3), Vec3(random.normal(), random.normal(), random.normal()).normalized())
                       .toRotationMatrix();
    const Vec3 t(random.uniform(-1, 1), random.uniform(-1, 1), random.uniform(-0.3, 0.3));
    const double c1 = random.uniform(0.7, 2.0), c2 = random.uniform(0.7, 2.0);
    const double alpha = random.alpha(0.01, 0.4), beta = random.alpha(0.01, 0.4);
    const Eigen::DiagonalMatrix<double, 3> k1_inverse(1.0 / c1, 1.0 / c1, 1.0), k2_inverse(1.0 / c2, 1.0 / c2, 1.0);
    const Mat3 f = k2_inverse * skew(t) * r * k1_inverse;  // Eq. 15 for scene-plane points
    const Mat4 f_ab = radial_fundamental(f, alpha, beta);
    const Mat4 f_wrong = radial_fundamental(f, alpha + 0.2, beta);
    double wrong = 0.0;
    for (int i = 0; i < 50; ++i) {
      const Vec3 world(random.uniform(-3, 3), random.uniform(-3, 3), random.uniform(4, 10));
      const Vec3 second = r * world + t;
      const auto x = DivisionModel(alpha).distort(c1 * world.hnormalized());
      const auto y = DivisionModel(beta).distort(c2 * second.hnormalized());
      if (!x || !y) continue;
      const double scale = f_ab.norm() * lift(*x).norm() * lift(*y).norm();
      EXPECT_LT(std::abs(lift(*y).dot(f_ab * lift(*x))), 1e-13 * scale);  // Eq. 16
      wrong = std::max(wrong, std::abs(lift(*y).dot(f_wrong * lift(*x))) / scale);
      ++checked;
    }
    EXPECT_GT(wrong, 1e-6);  // the constraint does depend on alpha
  }
  EXPECT_GT(checked, 2000);
}

}  // namespace
}  // namespace divcam::model
