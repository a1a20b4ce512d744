// Eq. 1, 3, 6: normalisation and the division model's two maps, with their domains.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "divcam/model/division.hpp"
#include "divcam/model/normalization.hpp"

namespace divcam::model {
namespace {

TEST(Normalization, Eq1CornersLandOnTheUnitCircle) {
  const Normalization norm(1280, 720);
  // The outer corners of the sensor (pixel edges, not centres) have |x| = 1 (Eq. 1).
  EXPECT_NEAR(norm.to_normalized({-0.5, -0.5}).norm(), 1.0, 1e-15);
  EXPECT_NEAR(norm.to_normalized({1279.5, 719.5}).norm(), 1.0, 1e-15);
  // The sensor centre is the origin.
  EXPECT_NEAR(norm.to_normalized({639.5, 359.5}).norm(), 0.0, 1e-15);
  // Eq. 1 for pixel (R, C) = (0, 0): x = (1 - W)/sqrt(W^2 + H^2).
  const double d = std::hypot(1280.0, 720.0);
  EXPECT_DOUBLE_EQ(norm.to_normalized({0, 0}).x(), (1.0 - 1280.0) / d);
  EXPECT_DOUBLE_EQ(norm.to_normalized({0, 0}).y(), (1.0 - 720.0) / d);
}

TEST(Normalization, Eq1RoundTripsForRandomSizesAndOffsets) {
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<int> size(2, 8000);
  std::uniform_real_distribution<double> u(-100.0, 9000.0), off(-20.0, 20.0);
  for (int i = 0; i < 1000; ++i) {
    const Normalization norm(size(rng), size(rng), {off(rng), off(rng)});
    const Vec2 p(u(rng), u(rng));
    EXPECT_LT((norm.to_pixel(norm.to_normalized(p)) - p).norm(), 1e-9 * (1 + p.norm()));
  }
}

TEST(DivisionModel, Eq3AndEq6RoundTripTo1e12Relative) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> alpha_dist(-0.9, 0.9), coord(-1.0, 1.0);
  int checked = 0;
  for (int i = 0; i < 20000; ++i) {
    const DivisionModel lens(alpha_dist(rng));
    const Vec2 x(coord(rng), coord(rng));
    const auto xi = lens.undistort(x);
    if (!xi) continue;
    const auto back = lens.distort(*xi);
    // Eq. 6 inverts Eq. 3 where Eq. 3 is one-to-one: inside C_alpha for alpha < 0, and
    // up to |x|^2 = 1/alpha (where r/(1 + alpha r^2) peaks) for alpha > 0. Near that
    // fold the inverse is ill-conditioned, so 1e-12 is asserted up to alpha |x|^2 = 1/2.
    const double s = lens.alpha() * x.squaredNorm();
    if (x.norm() > 1.0 || !(1.0 + s > 0.0 && s <= 0.5)) continue;
    ASSERT_TRUE(back.has_value());
    EXPECT_LE((*back - x).norm(), 1e-12 * std::max(1.0, x.norm()));
    ++checked;
  }
  EXPECT_GT(checked, 12000);
}

TEST(DivisionModel, Eq3IsSingularOnCAlpha) {
  const DivisionModel lens(-0.5);  // C_alpha has radius 1/sqrt(0.5)
  const Vec2 on_circle = Vec2(1.0, 1.0).normalized() * std::sqrt(2.0);
  EXPECT_FALSE(lens.undistort(on_circle).has_value());
  EXPECT_TRUE(lens.undistort(0.99 * on_circle).has_value());
}

TEST(DivisionModel, Eq6IsUndefinedBeyondOneOverFourAlpha) {
  const DivisionModel lens(0.25);  // distort needs |xi|^2 <= 1/(4 alpha) = 1
  EXPECT_TRUE(lens.distort({1.0, 0.0}).has_value());
  EXPECT_FALSE(lens.distort({1.0 + 1e-9, 0.0}).has_value());
  EXPECT_FALSE(lens.distort({std::nan(""), 0.0}).has_value());
}

}  // namespace
}  // namespace divcam::model
