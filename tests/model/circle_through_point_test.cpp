// Eq. 29-33: distorted lines through one point, their center line, curvature, center
// from the edge direction, and the alpha vote of a triplet (x, w, kappa).
#include <gtest/gtest.h>

#include <cmath>

#include "divcam/model/circle.hpp"
#include "divcam/model/circle_through_point.hpp"
#include "divcam/model/division.hpp"
#include "random_geometry.hpp"

namespace divcam::model {
namespace {

using testing::point_on_line;
using testing::projective_angle;
using testing::RandomGeometry;

// A point on the distorted image of a random scene line, with the line's tangent and
// curvature vector there, measured by central differences along the curve
// t -> distort(foot + t d) (independent of Eq. 29-33).
struct CurvePoint {
  DivisionModel lens;
  Vec3 line;
  Vec2 x;
  Vec2 normal;     // unit, perpendicular to the curve, random orientation
  Vec2 curvature;  // the curvature vector: kappa times the unit normal towards the center
};

std::optional<CurvePoint> random_curve_point(RandomGeometry& random) {
  CurvePoint c{DivisionModel(random.alpha(0.05, 0.9)), random.scene_line(random.uniform(0.02, 0.4)), {}, {}, {}};
  const double t = random.uniform(-0.3, 0.3), h = 1e-4;
  const auto minus = c.lens.distort(point_on_line(c.line, t - h));
  const auto mid = c.lens.distort(point_on_line(c.line, t));
  const auto plus = c.lens.distort(point_on_line(c.line, t + h));
  if (!minus || !mid || !plus) return std::nullopt;
  const Vec2 first = (*plus - *minus) / (2.0 * h);
  const Vec2 second = (*plus - 2.0 * *mid + *minus) / (h * h);
  const Vec2 tangent = first.normalized();
  c.x = *mid;
  c.normal = (random.uniform(0, 1) < 0.5 ? 1.0 : -1.0) * Vec2(-tangent.y(), tangent.x());
  c.curvature = (second - second.dot(tangent) * tangent) / first.squaredNorm();
  return c;
}

TEST(CircleThroughPoint, Eq29CentersOfLinesThroughXLieOnTheCenterLine) {
  RandomGeometry random(29);
  for (int i = 0; i < 3000; ++i) {
    const DivisionModel lens(random.alpha(0.02, 0.9));
    const Vec2 x = random.point_in_disk(1.0);
    const auto xi = lens.undistort(x);
    if (!xi) continue;
    // A random scene line through xi; its distorted image passes through x.
    const Vec3 line = xi->homogeneous().cross((*xi + random.unit_vector()).homogeneous());
    const Vec3 center = circle_center_of_line(line, lens.alpha());
    const Vec3 center_line = center_line_through_point(x, lens.alpha());
    EXPECT_LT(std::abs(center_line.normalized().dot(center.normalized())), 1e-13);
  }
}

TEST(CircleThroughPoint, Eq31CurvatureMatchesTheDistortedCurve) {
  RandomGeometry random(31);
  int checked = 0;
  for (int i = 0; i < 3000; ++i) {
    const auto c = random_curve_point(random);
    if (!c) continue;
    const auto kappa = arc_curvature(c->x, c->normal, c->lens.alpha());
    ASSERT_TRUE(kappa.has_value());
    // Eq. 30: m = x + w / kappa, so the curvature vector is kappa w for the paper's w.
    const Vec2 w = c->normal.dot(c->x) < 0.0 ? Vec2(-c->normal) : c->normal;
    EXPECT_LT((*kappa * w - c->curvature).norm(), 1e-5 * (1.0 + c->curvature.norm()));
    ++checked;
  }
  EXPECT_GT(checked, 2000);
}

TEST(CircleThroughPoint, Eq32CenterFromTheEdgeDirectionIsTheCircleCenter) {
  RandomGeometry random(32);
  for (int i = 0; i < 3000; ++i) {
    const DivisionModel lens(random.alpha(0.02, 0.9));
    // Distances down to 1e-7: centers far away or (0) at infinity.
    const double distance = i % 10 == 0 ? 0.0 : std::pow(10.0, random.uniform(-7.0, -0.4));
    const Vec3 line = random.scene_line(distance);
    const auto x = lens.distort(point_on_line(line, random.uniform(-0.5, 0.5)));
    if (!x) continue;
    // The normal from the gradient of P = l . (x, 1 + alpha x^2), any orientation.
    const Vec2 normal = (2.0 * lens.alpha() * line.z() * *x + line.head<2>()) * random.uniform(-3.0, 3.0);
    const auto center = arc_center(*x, normal, lens.alpha());
    ASSERT_TRUE(center.has_value());
    EXPECT_LT(projective_angle(*center, circle_center_of_line(line, lens.alpha())), 1e-12);
  }
}

TEST(CircleThroughPoint, Eq33TripletVotesForAlpha) {
  RandomGeometry random(33);
  for (int i = 0; i < 3000; ++i) {
    const auto c = random_curve_point(random);
    if (!c) continue;
    // With the measured curvature (finite differences) ...
    const Vec2 w = c->normal.dot(c->x) < 0.0 ? Vec2(-c->normal) : c->normal;
    const double measured = c->curvature.dot(w);
    const auto vote = alpha_vote(c->x, c->normal, measured);
    ASSERT_TRUE(vote.has_value());
    EXPECT_NEAR(*vote, c->lens.alpha(), 1e-4 * (1.0 + std::abs(c->lens.alpha())));
    // ... and exactly with Eq. 31's: Eq. 33 inverts Eq. 31.
    const double exact = *arc_curvature(c->x, c->normal, c->lens.alpha());
    EXPECT_NEAR(*alpha_vote(c->x, c->normal, exact), c->lens.alpha(), 1e-12);
  }
  // A straight arc votes for alpha = 0.
  EXPECT_EQ(*alpha_vote({0.3, 0.1}, {1.0, 0.0}, 0.0), 0.0);
}

TEST(CircleThroughPoint, DomainViolationsAreReportedInvalid) {
  // Eq. 31 at 1 - alpha x^2 = 0 (the fold of Eq. 3 for alpha > 0).
  EXPECT_FALSE(arc_curvature({0.5, 0.0}, {1.0, 0.0}, 4.0).has_value());
  EXPECT_TRUE(arc_curvature({0.5, 0.0}, {1.0, 0.0}, 3.0).has_value());
  // Zero or non-finite normals.
  EXPECT_FALSE(arc_curvature({0.5, 0.0}, {0.0, 0.0}, 0.3).has_value());
  EXPECT_FALSE(arc_center({0.5, 0.0}, {NAN, 1.0}, 0.3).has_value());
  EXPECT_FALSE(alpha_vote({0.5, 0.0}, {0.0, 0.0}, 1.0).has_value());
  // Eq. 33 infinite: kappa x^2 + 2 <w, x> = 0.
  EXPECT_FALSE(alpha_vote({0.5, 0.0}, {1.0, 0.0}, -4.0).has_value());
  EXPECT_FALSE(alpha_vote({0.5, 0.0}, {1.0, 0.0}, NAN).has_value());
  // A radial arc (<w, x> = 0) is a line through the origin: center at infinity along w.
  const auto radial = arc_center({0.5, 0.0}, {0.0, 2.0}, 0.3);
  ASSERT_TRUE(radial.has_value());
  EXPECT_EQ(radial->z(), 0.0);
  EXPECT_EQ(*arc_curvature({0.5, 0.0}, {0.0, 2.0}, 0.3), 0.0);
}

}  // namespace
}  // namespace divcam::model
