// Eq. 18-20: poles and polars with respect to a circle, and the pole of a scene line with
// respect to C_alpha.
#include <gtest/gtest.h>

#include <cmath>

#include "divcam/core/error.hpp"
#include "divcam/model/circle.hpp"
#include "divcam/model/pole_polar.hpp"
#include "random_geometry.hpp"

namespace divcam::model {
namespace {

using testing::point_on_line;
using testing::projective_angle;
using testing::RandomGeometry;

Circle random_circle(RandomGeometry& random) { return {random.point_in_disk(2.0), random.uniform(0.05, 4.0)}; }

TEST(PolePolar, Eq18PolarIsTheLineOfItsDefinition) {
  // Every l on the polar of p satisfies <p - m, l - m> = r^2.
  RandomGeometry random(18);
  for (int i = 0; i < 2000; ++i) {
    const Circle k = random_circle(random);
    const Vec2 p = random.point_in_disk(5.0);
    const Vec3 line = polar(random.uniform(0.1, 10.0) * p.homogeneous(), k);
    for (double t : {-3.0, 0.0, 2.5}) {
      const Vec2 l = point_on_line(line, t);
      EXPECT_NEAR((p - k.center).dot(l - k.center), k.radius_squared, 1e-11 * (1.0 + (p - k.center).norm() * (1.0 + std::abs(t))));
    }
  }
}

TEST(PolePolar, Eq18PoleAndPolarAreInverse) {
  RandomGeometry random(180);
  for (int i = 0; i < 2000; ++i) {
    const Circle k = random_circle(random);
    const Vec3 p = random.point_in_disk(5.0).homogeneous();
    EXPECT_LT(projective_angle(*pole(polar(p, k), k), p), 1e-12);
    const Vec3 line = random.scene_line(random.uniform(0.0, 3.0));
    EXPECT_LT(projective_angle(polar(*pole(line, k), k), line), 1e-12);
  }
}

TEST(PolePolar, Eq18TangentsFromAnOutsidePointTouchWhereThePolarCrosses) {
  // For p outside K the polar meets K in two points q, and the line p q is tangent there:
  // <q - m, q - p> = 0.
  RandomGeometry random(181);
  for (int i = 0; i < 2000; ++i) {
    const Circle k = random_circle(random);
    const double r = std::sqrt(k.radius_squared);
    const Vec2 p = k.center + random.unit_vector() * r * random.uniform(1.05, 10.0);
    const Vec3 line = polar(p.homogeneous(), k);
    // The polar's crossings with K, from its foot point nearest m.
    const Vec2 n = line.head<2>() / line.head<2>().norm();
    const double offset = line.dot(k.center.homogeneous()) / line.head<2>().norm();
    const Vec2 foot = k.center - offset * n;
    const double half = std::sqrt(k.radius_squared - offset * offset);
    for (double side : {-1.0, 1.0}) {
      const Vec2 q = foot + side * half * Vec2(-n.y(), n.x());
      EXPECT_NEAR((q - k.center).dot(q - p), 0.0, 1e-12 * (1.0 + (p - k.center).squaredNorm()));
    }
  }
}

TEST(PolePolar, Eq19And20PoleOfASceneLineWithRespectToCAlphaIsPlusMinusTwoM) {
  RandomGeometry random(20);
  for (int i = 0; i < 2000; ++i) {
    const double alpha = random.alpha(0.02, 2.0);
    const Vec3 line = random.scene_line(random.uniform(1e-6, 3.0));
    const Vec3 center = circle_center_of_line(line, alpha);
    const Vec3 p = pole_of_scene_line(center, alpha);
    // The general pole (Eq. 18) with respect to C_alpha agrees.
    EXPECT_LT(projective_angle(*pole(line, *c_alpha(alpha)), p), 1e-12);
    // Eq. 19: <p, xi> = 1/|alpha| along the scene line.
    const Vec2 xi = point_on_line(line, random.uniform(-3.0, 3.0));
    EXPECT_NEAR(p.head<2>().dot(xi) / p.z(), 1.0 / std::abs(alpha), 1e-8 / std::abs(alpha));
    // Eq. 20: p = sign(alpha) 2 m.
    if (std::abs(center.z()) > 1e-3 * center.norm()) {
      const Vec2 m = center.head<2>() / center.z();
      EXPECT_LT((p.hnormalized() - (alpha > 0 ? 2.0 : -2.0) * m).norm(), 1e-12 * (1.0 + m.norm()));
    }
  }
  EXPECT_THROW(pole_of_scene_line({1.0, 0.0, 1.0}, 0.0), Error);
}

TEST(PolePolar, SpecialPositionsStayHomogeneous) {
  const Circle k{{1.0, 2.0}, 4.0};
  // The polar of the center is the line at infinity; the pole of a line through the
  // center is a point at infinity (in the direction of the line's normal).
  const Vec3 at_infinity = polar(k.center.homogeneous(), k);
  EXPECT_EQ(at_infinity.head<2>(), Vec2::Zero());
  EXPECT_NE(at_infinity.z(), 0.0);
  const Vec3 through_center(1.0, 1.0, -3.0);
  const Vec3 p = *pole(through_center, k);
  EXPECT_EQ(p.z(), 0.0);
  EXPECT_LT(projective_angle(p, Vec3(1.0, 1.0, 0.0)), 1e-15);
  // A point circle or an imaginary one has no poles.
  EXPECT_FALSE(pole(through_center, Circle{{0.0, 0.0}, 0.0}).has_value());
  EXPECT_FALSE(pole(through_center, Circle{{0.0, 0.0}, -1.0}).has_value());
}

}  // namespace
}  // namespace divcam::model
