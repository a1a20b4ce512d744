// Eq. 7-10 and Sec. 4.2, 4.7: scene lines distort to circles with homogeneous centers
// (n, s) = (a, b, -2 alpha c), the alpha vote of a circle, and the circle C_alpha.
#include <gtest/gtest.h>

#include <cmath>

#include "divcam/core/error.hpp"
#include "divcam/model/circle.hpp"
#include "divcam/model/division.hpp"
#include "random_geometry.hpp"

namespace divcam::model {
namespace {

using testing::point_on_line;
using testing::RandomGeometry;

// The circle through three points, computed from scratch (perpendicular bisectors).
Circle circumcircle(const Vec2& p, const Vec2& q, const Vec2& r) {
  Mat2 a;
  a << 2.0 * (q - p).transpose(), 2.0 * (r - p).transpose();
  const Vec2 b(q.squaredNorm() - p.squaredNorm(), r.squaredNorm() - p.squaredNorm());
  const Vec2 m = a.inverse() * b;
  return {m, (p - m).squaredNorm()};
}

TEST(SceneLineCircle, Eq7to9PointsOfRandomSceneLinesLandOnThePredictedCircle) {
  RandomGeometry random(7);
  int checked = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const DivisionModel lens(random.alpha());
    // Distances down to 1e-6 put the center up to ~1e6 units away.
    const double distance = std::pow(10.0, random.uniform(-6.0, 0.3));
    const Vec3 line = random.scene_line(distance);
    const Vec3 center = circle_center_of_line(line, lens.alpha());
    const auto circle = circle_of_center(center, lens.alpha());
    for (int i = 0; i < 50; ++i) {
      const auto x = lens.distort(point_on_line(line, random.uniform(-2.0, 2.0)));
      if (!x || x->norm() > 1.5) continue;
      // Everywhere: the stable distance of circle.hpp.
      EXPECT_LT(std::abs(*signed_distance_to_distorted_line(line, lens.alpha(), *x)), 1e-10);
      // With the paper's C(m, r^2) where m is not too far to subtract (|m| < 1e5).
      if (circle && circle->center.norm() < 1e5) {
        EXPECT_NEAR((*x - circle->center).norm(), std::sqrt(circle->radius_squared), 1e-10);
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 10000);
}

TEST(SceneLineCircle, Eq9PowerOfTheOriginIsOneOverAlphaForCircumcircles) {
  // Sec. 4.2: any three distorted points of a scene line span a circle whose vote
  // 1/(m^2 - r^2) is alpha, and whose center is (n, s).
  RandomGeometry random(9);
  int checked = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const DivisionModel lens(random.alpha(0.05, 0.9));
    const Vec3 line = random.scene_line(random.uniform(0.1, 1.0));
    const auto p = lens.distort(point_on_line(line, random.uniform(-1.0, -0.3)));
    const auto q = lens.distort(point_on_line(line, random.uniform(-0.2, 0.2)));
    const auto r = lens.distort(point_on_line(line, random.uniform(0.3, 1.0)));
    if (!p || !q || !r) continue;
    const Circle circle = circumcircle(*p, *q, *r);
    const Vec3 center = circle_center_of_line(line, lens.alpha());
    EXPECT_NEAR(*alpha_vote(circle), lens.alpha(), 1e-8 * std::abs(lens.alpha()));
    EXPECT_LT((circle.center - center.head<2>() / center.z()).norm(), 1e-8 * (1.0 + circle.center.norm()));
    ++checked;
  }
  EXPECT_GT(checked, 1000);
}

TEST(SceneLineCircle, Eq10CenterGivesBackItsSceneLine) {
  RandomGeometry random(10);
  for (int trial = 0; trial < 1000; ++trial) {
    const double alpha = random.alpha();
    const Vec3 line = random.scene_line(random.uniform(0.01, 2.0));
    const Vec3 center = circle_center_of_line(line, alpha);
    const Vec3 back = line_of_circle_center(center, alpha);
    EXPECT_LT((back - line).norm(), 1e-14 * line.norm());
    // Eq. 10: <m, xi> = 1/(2 alpha) along the whole scene line.
    const Vec2 m = center.head<2>() / center.z();
    const Vec2 xi = point_on_line(line, random.uniform(-5.0, 5.0));
    EXPECT_NEAR(m.dot(xi) * 2.0 * alpha, 1.0, 1e-9);
  }
  EXPECT_THROW(line_of_circle_center({1.0, 0.0, 1.0}, 0.0), Error);
}

TEST(SceneLineCircle, HomogeneousCenterStaysFiniteForLinesThroughTheOrigin) {
  RandomGeometry random(11);
  for (int trial = 0; trial < 300; ++trial) {
    const DivisionModel lens(random.alpha());
    const Vec3 line = random.scene_line(0.0);
    const Vec3 center = circle_center_of_line(line, lens.alpha());
    ASSERT_TRUE(center.allFinite());
    EXPECT_EQ(center.z(), 0.0);  // the center at infinity, in the direction of the normal
    EXPECT_FALSE(radius_squared(center, lens.alpha()).has_value());
    EXPECT_FALSE(circle_of_center(center, lens.alpha()).has_value());
    // The line is undistorted as a whole (radial distortion), so the distance to its
    // image is the distance to the line itself.
    const Vec2 x = random.point_in_disk(1.0);
    const double to_line = line.dot(x.homogeneous()) / line.head<2>().norm();
    EXPECT_NEAR(*signed_distance_to_distorted_line(line, lens.alpha(), x), to_line, 1e-15);
    const auto on_image = lens.distort(point_on_line(line, random.uniform(-0.5, 0.5)));
    ASSERT_TRUE(on_image.has_value());
    EXPECT_NEAR(line.dot(on_image->homogeneous()), 0.0, 1e-15 * line.norm());
  }
}

TEST(SceneLineCircle, SignedDistanceIsTheEuclideanDistanceToTheCircle) {
  RandomGeometry random(12);
  for (int trial = 0; trial < 2000; ++trial) {
    const double alpha = random.alpha();
    const Vec3 line = random.scene_line(random.uniform(0.05, 0.5));
    const auto circle = circle_of_center(circle_center_of_line(line, alpha), alpha);
    if (!circle || !(circle->radius_squared > 0.0)) continue;
    const Vec2 x = random.point_in_disk(1.2);
    // Independent truth: the nearest point of the circle lies on the ray from its center.
    const double r = std::sqrt(circle->radius_squared);
    const double expected = (x - circle->center).norm() - r;
    const double d = *signed_distance_to_distorted_line(line, alpha, x);
    EXPECT_NEAR(std::abs(d), std::abs(expected), 1e-12 * (1.0 + r));
    // The sign follows l . (x, 1 + alpha x^2).
    const double power = line.dot(Vec3(x.x(), x.y(), 1.0 + alpha * x.squaredNorm()));
    if (std::abs(d) > 1e-9) {
      EXPECT_EQ(d > 0.0, power > 0.0);
    }
  }
}

TEST(SceneLineCircle, DomainViolationImaginaryCircleIsReportedInvalid) {
  // For alpha > 0 a scene line farther than 1/(2 sqrt(alpha)) from the origin lies outside
  // Eq. 6's domain: no sensor point sees it, r^2 < 0 (Eq. 9), and no distance exists.
  RandomGeometry random(13);
  for (int trial = 0; trial < 200; ++trial) {
    const DivisionModel lens(random.uniform(0.05, 0.9));
    const double limit = 0.5 / std::sqrt(lens.alpha());
    const Vec3 line = random.scene_line(limit * random.uniform(1.001, 3.0));
    const Vec3 center = circle_center_of_line(line, lens.alpha());
    EXPECT_LT(*radius_squared(center, lens.alpha()), 0.0);
    EXPECT_FALSE(signed_distance_to_distorted_line(line, lens.alpha(), random.point_in_disk(1.0)).has_value());
    EXPECT_FALSE(lens.distort(point_on_line(line, random.uniform(-3.0, 3.0))).has_value());
  }
  EXPECT_FALSE(signed_distance_to_distorted_line(Vec3::Zero(), 0.1, {0.1, 0.2}).has_value());
  EXPECT_FALSE(signed_distance_to_distorted_line({1.0, NAN, 0.0}, 0.1, {0.1, 0.2}).has_value());
}

TEST(SceneLineCircle, Sec42VoteOfACircleThroughTheOriginIsInvalid) {
  // m^2 == r^2: the circle passes through the origin, which no finite alpha explains.
  EXPECT_FALSE(alpha_vote(Circle{{3.0, 4.0}, 25.0}).has_value());
  EXPECT_NEAR(*alpha_vote(Circle{{3.0, 4.0}, 24.0}), 1.0, 1e-15);
  EXPECT_NEAR(*alpha_vote(Circle{{3.0, 4.0}, 27.0}), -0.5, 1e-15);
}

TEST(CAlpha, Sec47DistortedLinesCrossCAlphaOrthogonallyForPositiveAlpha) {
  RandomGeometry random(14);
  int checked = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    const double alpha = random.uniform(0.05, 2.0);
    const Vec3 line = random.scene_line(random.uniform(0.01, 0.49 / std::sqrt(alpha)));
    const auto circle = circle_of_center(circle_center_of_line(line, alpha), alpha);
    if (!circle || circle->center.norm() > 1e4) continue;
    const auto defect = c_alpha_defect(*circle, alpha);
    ASSERT_TRUE(defect.has_value());
    EXPECT_LT(*defect, 1e-9);
    ++checked;
  }
  EXPECT_GT(checked, 900);
}

TEST(CAlpha, Sec47DistortedLinesCrossCAlphaInAntipodalPointsForNegativeAlpha) {
  RandomGeometry random(15);
  for (int trial = 0; trial < 1000; ++trial) {
    const double alpha = -random.uniform(0.05, 2.0);
    const Vec3 line = random.scene_line(random.uniform(0.01, 5.0));
    const auto circle = circle_of_center(circle_center_of_line(line, alpha), alpha);
    ASSERT_TRUE(circle.has_value());
    if (circle->center.norm() > 1e4) continue;
    const auto points = intersect(*circle, *c_alpha(alpha));
    ASSERT_TRUE(points.has_value());
    EXPECT_LT(((*points)[0] + (*points)[1]).norm(), 1e-9 * (1.0 + circle->center.norm()));
    EXPECT_LT(*c_alpha_defect(*circle, alpha), 1e-9 * (1.0 + circle->center.norm()));
  }
}

TEST(CAlpha, Sec47OnlyDistortedLinesHaveTheProperty) {
  // "Precisely when": circles crossing C_alpha whose vote is not alpha fail the test.
  RandomGeometry random(16);
  int checked = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const double alpha = random.alpha(0.1, 2.0);
    const double other = alpha * random.uniform(1.1, 3.0);  // the alpha this circle votes for
    const Vec2 m = random.unit_vector() * random.uniform(0.5, 5.0) / std::sqrt(std::abs(alpha));
    const Circle circle{m, m.squaredNorm() - 1.0 / other};
    const auto defect = c_alpha_defect(circle, alpha);
    if (!defect) continue;
    EXPECT_GT(*defect, 1e-3);
    // The same circle is a distorted line of the alpha it votes for.
    const auto own = c_alpha_defect(circle, *alpha_vote(circle));
    if (own) {
      EXPECT_LT(*own, 1e-9);
    }
    ++checked;
  }
  EXPECT_GT(checked, 500);
}

TEST(CAlpha, UndefinedForAlphaZeroAndForCirclesThatMissIt) {
  EXPECT_FALSE(c_alpha(0.0).has_value());
  EXPECT_FALSE(c_alpha_defect(Circle{{1.0, 0.0}, 1.0}, 0.0).has_value());
  EXPECT_NEAR(c_alpha(-0.25)->radius_squared, 4.0, 1e-15);
  // A small circle far outside C_1, and one nested inside it: no crossing, no verdict.
  EXPECT_FALSE(c_alpha_defect(Circle{{5.0, 0.0}, 1.0}, 1.0).has_value());
  EXPECT_FALSE(c_alpha_defect(Circle{{0.1, 0.0}, 0.01}, 1.0).has_value());
}

}  // namespace
}  // namespace divcam::model
