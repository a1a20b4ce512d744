// Eq. 1, 3, 6: normalisation and the division model's two maps, with their domains.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "divcam/core/error.hpp"
#include "divcam/model/division.hpp"
#include "divcam/model/normalization.hpp"

namespace divcam::model {
namespace {

TEST(Normalization, Eq1CornersLandOnTheUnitCircle) {
  const Normalization norm(1280, 720);
  // The outer corners of the sensor (pixel edges, not centers) have |x| = 1 (Eq. 1).
  EXPECT_NEAR(norm.to_normalized({-0.5, -0.5}).norm(), 1.0, 1e-15);
  EXPECT_NEAR(norm.to_normalized({1279.5, 719.5}).norm(), 1.0, 1e-15);
  // The sensor center is the origin.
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

TEST(Normalization, Eq1RejectsEmptySizesAndNonFiniteOffsets) {
  EXPECT_THROW(Normalization(0, 720), Error);
  EXPECT_THROW(Normalization(1280, -1), Error);
  EXPECT_THROW(Normalization(1280, 720, {NAN, 0.0}), Error);
  EXPECT_NO_THROW(Normalization(1280, 720, {3.5, -2.0}));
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

TEST(DivisionModel, Eq4RelativeDistortionIsAlphaXSquared) {
  // Eq. 4: alpha x^2 = (|x| - |xi|) / |xi|; at the sensor corners (|x| = 1) it is alpha.
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> alpha_dist(-0.5, 0.5), coord(-0.7, 0.7);
  for (int i = 0; i < 5000; ++i) {
    const DivisionModel lens(alpha_dist(rng));
    const Vec2 x(coord(rng), coord(rng));
    const Vec2 xi = *lens.undistort(x);
    EXPECT_NEAR((x.norm() - xi.norm()) / xi.norm(), lens.alpha() * x.squaredNorm(), 1e-13);
  }
}

TEST(DivisionModel, Eq6InvertsEq3ExactlyOnTheInvertibleDomain) {
  // undistort_is_invertible_at() is the domain of the round trip: where it holds,
  // Eq. 6 o Eq. 3 is the identity; where it fails (beyond the fold for alpha > 0, beyond
  // C_alpha for alpha < 0), Eq. 6 returns a different point: the other preimage.
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> alpha_dist(-2.0, 2.0), coord(-1.5, 1.5);
  int inside = 0, outside = 0;
  for (int i = 0; i < 20000; ++i) {
    const DivisionModel lens(alpha_dist(rng));
    const Vec2 x(coord(rng), coord(rng));
    const auto xi = lens.undistort(x);
    if (!xi) continue;
    const auto back = lens.distort(*xi);
    ASSERT_TRUE(back.has_value());  // Eq. 3's image is always within Eq. 6's domain
    const double s = lens.alpha() * x.squaredNorm();
    if (lens.undistort_is_invertible_at(x)) {
      // sqrt(1/4 - alpha xi^2) = |1 - s| / (2 (1 + s)) amplifies rounding by 1/|1 - s|.
      EXPECT_LE((*back - x).norm(), 1e-14 * x.norm() / std::max(std::abs(1.0 - s), 1e-3)) << s;
      ++inside;
    } else if (std::abs(1.0 - s) > 1e-6 && std::abs(1.0 + s) > 1e-6) {
      EXPECT_GT((*back - x).norm(), 1e-9 * x.norm());
      ++outside;
    }
  }
  EXPECT_GT(inside, 5000);
  EXPECT_GT(outside, 2000);
  EXPECT_FALSE(DivisionModel(0.1).undistort_is_invertible_at({NAN, 0.0}));
}

TEST(DivisionModel, BatchesReportEveryDomainViolationLikeSinglePoints) {
  std::mt19937_64 rng(36);
  std::uniform_real_distribution<double> coord(-1.6, 1.6);
  for (double alpha : {-0.5, -0.1, 0.0, 0.3, 0.9}) {
    const DivisionModel lens(alpha);
    std::vector<Vec2> in(2000);
    for (auto& p : in) p = {coord(rng), coord(rng)};
    in[0] = {NAN, 0.0};
    in[1] = {INFINITY, 1.0};
    if (alpha < 0.0) in[2] = {std::sqrt(-1.0 / alpha), 0.0};  // on C_alpha
    std::vector<Vec2> out(in.size(), Vec2(7.0, 7.0));
    std::vector<std::uint8_t> valid(in.size());
    for (int direction = 0; direction < 2; ++direction) {
      const std::size_t count = direction == 0 ? lens.undistort(in, out, valid) : lens.distort(in, out, valid);
      std::size_t expected_count = 0;
      for (std::size_t i = 0; i < in.size(); ++i) {
        const auto single = direction == 0 ? lens.undistort(in[i]) : lens.distort(in[i]);
        ASSERT_EQ(valid[i] != 0, single.has_value()) << "alpha " << alpha << " point " << i;
        if (single) {
          EXPECT_EQ(out[i], *single);
          ++expected_count;
        }
      }
      EXPECT_EQ(count, expected_count);
      EXPECT_FALSE(valid[0] || valid[1]);
    }
  }
}

TEST(DivisionModel, BadBatchSizesAndBadAlphaThrow) {
  const DivisionModel lens(0.1);
  std::vector<Vec2> in(3), out(2);
  std::vector<std::uint8_t> valid(3);
  EXPECT_THROW(lens.undistort(in, out, valid), Error);
  EXPECT_THROW(lens.distort(in, out, valid), Error);
  EXPECT_THROW(DivisionModel{NAN}, Error);
  EXPECT_THROW(DivisionModel{INFINITY}, Error);
}

TEST(DivisionModel, Eq6IsDefinedEverywhereForBarrelDistortion) {
  // alpha <= 0: 1/4 - alpha xi^2 >= 1/4, so every finite scene point has an image, and it
  // lies inside C_alpha (|x|^2 < -1/alpha), the image of the plane at infinity.
  std::mt19937_64 rng(61);
  std::uniform_real_distribution<double> alpha_dist(-2.0, 0.0), coord(-1e6, 1e6);
  for (int i = 0; i < 5000; ++i) {
    const DivisionModel lens(alpha_dist(rng));
    const auto x = lens.distort({coord(rng), coord(rng)});
    ASSERT_TRUE(x.has_value());
    if (lens.alpha() < 0.0) {
      EXPECT_LT(x->squaredNorm(), -1.0 / lens.alpha());
    }
  }
}

}  // namespace
}  // namespace divcam::model
