// Eq. 21-23: the cross-ratio of four collinear points and of four concurrent lines, on
// homogeneous coordinates, its projective invariance, and the least-squares projection
// of nearly collinear input.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "divcam/model/circle.hpp"
#include "divcam/model/cross_ratio.hpp"
#include "divcam/model/division.hpp"
#include "divcam/model/pole_polar.hpp"
#include "random_geometry.hpp"

namespace divcam::model {
namespace {

using testing::point_on_line;
using testing::RandomGeometry;

// (a, b; c, d) of four positions on one line, the classical affine formula (Eq. 26-27).
double affine_cross_ratio(double a, double b, double c, double d) {
  return (a - c) * (d - b) / ((a - d) * (c - b));
}

struct Collinear {
  std::array<Vec3, 4> points;
  double expected;
};

// Four points at random positions of a random line, with random homogeneous scales.
Collinear random_collinear(RandomGeometry& random) {
  const Vec3 line = random.scene_line(random.uniform(0.0, 3.0));
  Collinear out;
  std::array<double, 4> t;
  for (int k = 0; k < 4; ++k) {
    t[k] = random.uniform(-3.0, 3.0);
    out.points[k] = random.uniform(0.1, 10.0) * point_on_line(line, t[k]).homogeneous();
  }
  out.expected = affine_cross_ratio(t[0], t[1], t[2], t[3]);
  return out;
}

double relative_error(double value, double expected) {
  return std::abs(value - expected) / std::max(1.0, std::abs(expected));
}

TEST(CrossRatio, Eq21EqualsTheAffineRatioOfPositionsOnTheLine) {
  RandomGeometry random(21);
  for (int trial = 0; trial < 5000; ++trial) {
    const Collinear c = random_collinear(random);
    const auto r = cross_ratio(c.points[0], c.points[1], c.points[2], c.points[3]);
    if (std::abs(c.expected) > 1e6) continue;  // nearly coincident positions
    ASSERT_TRUE(r.has_value());
    EXPECT_LT(relative_error(r->value, c.expected), 1e-10);
    EXPECT_LT(r->collinearity, 1e-14);
  }
}

TEST(CrossRatio, Eq21IsInvariantUnderRandomHomographies) {
  RandomGeometry random(210);
  for (int trial = 0; trial < 5000; ++trial) {
    const Collinear c = random_collinear(random);
    if (std::abs(c.expected) > 1e4 || std::abs(c.expected) < 1e-4) continue;
    const Mat3 h = random.homography();
    std::array<Vec3, 4> mapped;
    for (int k = 0; k < 4; ++k) mapped[k] = random.uniform(-5.0, 5.0) * h * c.points[k];
    const auto r = cross_ratio(mapped[0], mapped[1], mapped[2], mapped[3]);
    ASSERT_TRUE(r.has_value());
    EXPECT_LT(relative_error(r->value, c.expected), 1e-9);
  }
}

TEST(CrossRatio, Eq21PermutationIdentities) {
  // (a, b; d, c) = 1 / (a, b; c, d), (a, c; b, d) = 1 - (a, b; c, d), (b, a; d, c) = (a, b; c, d).
  RandomGeometry random(211);
  for (int trial = 0; trial < 2000; ++trial) {
    const Collinear c = random_collinear(random);
    const auto& [a, b, cc, d] = c.points;
    const auto base = cross_ratio(a, b, cc, d);
    const auto swapped = cross_ratio(a, b, d, cc);
    const auto complement = cross_ratio(a, cc, b, d);
    const auto pairs = cross_ratio(b, a, d, cc);
    if (!base || !swapped || !complement || !pairs || std::abs(base->value) > 1e4 ||
        std::abs(base->value) < 1e-4) {
      continue;
    }
    EXPECT_LT(relative_error(swapped->value, 1.0 / base->value), 1e-10);
    EXPECT_LT(relative_error(complement->value, 1.0 - base->value), 1e-10);
    EXPECT_LT(relative_error(pairs->value, base->value), 1e-10);
  }
}

TEST(CrossRatio, ConcurrentLinesEqualTheirCrossingsWithATransversal) {
  // Duality (Sec. 4.9): the cross-ratio of four lines through one point is that of the
  // four points where any fifth line crosses them.
  RandomGeometry random(212);
  for (int trial = 0; trial < 3000; ++trial) {
    const Vec3 common = random.point_in_disk(3.0).homogeneous();
    std::array<Vec3, 4> lines, crossings;
    const Vec3 transversal = random.scene_line(random.uniform(0.0, 3.0));
    for (int k = 0; k < 4; ++k) {
      lines[k] = common.cross(random.point_in_disk(3.0).homogeneous());
      crossings[k] = lines[k].cross(transversal);
    }
    const auto of_lines = cross_ratio_of_concurrent_lines(lines[0], lines[1], lines[2], lines[3]);
    const auto of_points = cross_ratio(crossings[0], crossings[1], crossings[2], crossings[3]);
    if (!of_lines || !of_points || std::abs(of_lines->value) > 1e4 || std::abs(of_lines->value) < 1e-4) continue;
    EXPECT_LT(relative_error(of_lines->value, of_points->value), 1e-9);
    // Lines map with the inverse transpose of a homography and keep their cross-ratio.
    const Mat3 h_inverse_transpose = random.homography().inverse().transpose();
    const auto mapped = cross_ratio_of_concurrent_lines(h_inverse_transpose * lines[0], h_inverse_transpose * lines[1],
                                                        h_inverse_transpose * lines[2], h_inverse_transpose * lines[3]);
    ASSERT_TRUE(mapped.has_value());
    EXPECT_LT(relative_error(mapped->value, of_lines->value), 1e-9);
    // The common point is the best-fit "line" of the four lines as dual points.
    EXPECT_LT(testing::projective_angle(of_lines->line, common), 1e-9);
  }
}

TEST(CrossRatio, Eq22LinesAndTheirPolesHaveTheSameCrossRatio) {
  RandomGeometry random(22);
  for (int trial = 0; trial < 2000; ++trial) {
    const Vec3 common = random.point_in_disk(3.0).homogeneous();
    const Circle k{random.point_in_disk(2.0), random.uniform(0.1, 4.0)};
    std::array<Vec3, 4> lines, poles;
    for (int i = 0; i < 4; ++i) {
      lines[i] = common.cross(random.point_in_disk(3.0).homogeneous());
      poles[i] = *pole(lines[i], k);
    }
    const auto of_lines = cross_ratio_of_concurrent_lines(lines[0], lines[1], lines[2], lines[3]);
    const auto of_poles = cross_ratio(poles[0], poles[1], poles[2], poles[3]);
    if (!of_lines || std::abs(of_lines->value) > 1e4 || std::abs(of_lines->value) < 1e-4) continue;
    ASSERT_TRUE(of_poles.has_value());
    EXPECT_LT(relative_error(of_poles->value, of_lines->value), 1e-9);
  }
}

TEST(CrossRatio, Eq23CircleCentersOfDistortedLinesHaveTheLinesCrossRatio) {
  // The centers are measured from the distorted image alone: circumcircles of three
  // distorted points of each line.
  RandomGeometry random(23);
  int checked = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const DivisionModel lens(random.alpha(0.05, 0.5));
    const Vec3 common = random.point_in_disk(0.5).homogeneous();
    std::array<Vec3, 4> lines, centers;
    bool visible = true;
    for (int k = 0; k < 4 && visible; ++k) {
      lines[k] = common.cross((common.head<2>() + random.unit_vector()).homogeneous());
      std::array<Vec2, 3> x;
      for (int i = 0; i < 3 && visible; ++i) {
        const auto p = lens.distort(point_on_line(lines[k], -0.4 + 0.4 * i));
        visible = p.has_value();
        if (p) x[i] = *p;
      }
      if (!visible) break;
      Mat2 a;
      a << 2.0 * (x[1] - x[0]).transpose(), 2.0 * (x[2] - x[0]).transpose();
      const Vec2 m = a.inverse() * Vec2(x[1].squaredNorm() - x[0].squaredNorm(), x[2].squaredNorm() - x[0].squaredNorm());
      centers[k] = m.homogeneous();
    }
    if (!visible) continue;
    const auto of_lines = cross_ratio_of_concurrent_lines(lines[0], lines[1], lines[2], lines[3]);
    const auto of_centers = cross_ratio(centers[0], centers[1], centers[2], centers[3]);
    if (!of_lines || !of_centers || std::abs(of_lines->value) > 1e3 || std::abs(of_lines->value) < 1e-3) continue;
    EXPECT_LT(relative_error(of_centers->value, of_lines->value), 1e-6);
    ++checked;
  }
  EXPECT_GT(checked, 1000);
}

TEST(CrossRatio, NearlyCollinearInputIsProjectedOntoTheBestFitLine) {
  RandomGeometry random(213);
  for (int trial = 0; trial < 2000; ++trial) {
    const Collinear c = random_collinear(random);
    if (std::abs(c.expected) > 1e2 || std::abs(c.expected) < 1e-2) continue;
    const double eps = std::pow(10.0, random.uniform(-9.0, -5.0));
    std::array<Vec3, 4> noisy;
    for (int k = 0; k < 4; ++k) {
      noisy[k] = c.points[k] + eps * c.points[k].norm() * Vec3(random.normal(), random.normal(), random.normal());
    }
    const auto r = cross_ratio(noisy[0], noisy[1], noisy[2], noisy[3]);
    ASSERT_TRUE(r.has_value());
    // The value moves by first order in the noise, and the residual reports the noise.
    EXPECT_LT(std::abs(r->value - c.expected), 1e4 * eps * (1.0 + std::abs(c.expected)));
    EXPECT_LT(r->collinearity, 10.0 * eps);
    EXPECT_GT(r->collinearity, 1e-3 * eps);
  }
}

TEST(CrossRatio, Eq21GradientMatchesFiniteDifferences) {
  RandomGeometry random(214);
  for (int trial = 0; trial < 300; ++trial) {
    const Collinear c = random_collinear(random);
    const auto r = cross_ratio(c.points[0], c.points[1], c.points[2], c.points[3]);
    if (!r || std::abs(r->value) > 1e2 || std::abs(r->value) < 1e-2) continue;
    for (int k = 0; k < 4; ++k) {
      EXPECT_NEAR(r->gradient[k].dot(c.points[k]), 0.0, 1e-9 * r->gradient[k].norm() * c.points[k].norm());
      for (int axis = 0; axis < 3; ++axis) {
        const double h = 1e-6 * c.points[k].norm();
        auto plus = c.points, minus = c.points;
        plus[k](axis) += h;
        minus[k](axis) -= h;
        const double numeric = (cross_ratio(plus[0], plus[1], plus[2], plus[3])->value -
                                cross_ratio(minus[0], minus[1], minus[2], minus[3])->value) /
                               (2.0 * h);
        EXPECT_NEAR(r->gradient[k](axis), numeric, 1e-4 * (1.0 + r->gradient[k].norm()));
      }
    }
  }
}

TEST(CrossRatio, DegenerateInputIsInvalid) {
  const Vec3 a(0, 0, 1), b(1, 0, 1), c(2, 0, 1), d(3, 0, 1);
  EXPECT_TRUE(cross_ratio(a, b, c, d).has_value());
  EXPECT_FALSE(cross_ratio(a, b, c, 2.0 * a).has_value());  // a == d: infinite
  EXPECT_FALSE(cross_ratio(a, b, -b, d).has_value());       // c == b: infinite
  EXPECT_FALSE(cross_ratio(Vec3::Zero(), b, c, d).has_value());
  EXPECT_FALSE(cross_ratio(a, Vec3(NAN, 0, 1), c, d).has_value());
  EXPECT_FALSE(cross_ratio(a, Vec3(INFINITY, 0, 1), c, d).has_value());
  EXPECT_FALSE(cross_ratio(a, a, 3.0 * a, -a).has_value());  // one point four times
  // a == c makes the numerator vanish: a legitimate 0, not an error.
  EXPECT_NEAR(cross_ratio(a, b, a, d)->value, 0.0, 1e-15);
  // Affine points and their homogenisation agree.
  EXPECT_NEAR(cross_ratio(Vec2(0, 0), Vec2(1, 0), Vec2(2, 0), Vec2(3, 0))->value, cross_ratio(a, b, c, d)->value,
              1e-15);
  EXPECT_NEAR(cross_ratio(a, b, c, d)->value, affine_cross_ratio(0, 1, 2, 3), 1e-15);
}

}  // namespace
}  // namespace divcam::model
