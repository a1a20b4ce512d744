// Eq. 34-37: the iterated (higher-order) division model, its inverse and domains, and the
// second-order correspondence k1 = a1 + a2, k2 = -a1 a2.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "divcam/core/error.hpp"
#include "divcam/model/division.hpp"
#include "divcam/model/iterated.hpp"
#include "random_geometry.hpp"

namespace divcam::model {
namespace {

using testing::RandomGeometry;

TEST(IteratedModel, OneStageIsTheDivisionModel) {
  RandomGeometry random(34);
  for (int i = 0; i < 2000; ++i) {
    const double alpha = random.alpha(0.0, 0.9);
    const IteratedDivisionModel iterated({alpha});
    const DivisionModel lens(alpha);
    const Vec2 x = random.point_in_disk(1.5);
    EXPECT_EQ(iterated.undistort(x), lens.undistort(x));
    EXPECT_EQ(iterated.distort(x), lens.distort(x));
  }
  EXPECT_EQ(IteratedDivisionModel({}).undistort({0.3, 0.4}), Vec2(0.3, 0.4));  // n = 0: identity
  EXPECT_THROW(IteratedDivisionModel({0.1, NAN}), Error);
}

TEST(IteratedModel, Eq35InvertsEq34OnTheInvertibleDomain) {
  RandomGeometry random(35);
  int checked = 0;
  for (int i = 0; i < 5000; ++i) {
    std::vector<double> alphas(1 + i % 4);
    for (double& a : alphas) a = random.alpha(0.0, 0.4);
    const IteratedDivisionModel model(alphas);
    const Vec2 x = random.point_in_disk(1.0);
    if (!model.undistort_is_invertible_at(x)) continue;
    const auto xi = model.undistort(x);
    ASSERT_TRUE(xi.has_value());
    const auto back = model.distort(*xi);
    ASSERT_TRUE(back.has_value());
    EXPECT_LT((*back - x).norm(), 1e-12 * std::max(1.0, x.norm()));
    ++checked;
  }
  EXPECT_GT(checked, 4000);
}

TEST(IteratedModel, Eq36And37AreTheSecondOrderModel) {
  RandomGeometry random(36);
  for (int i = 0; i < 5000; ++i) {
    const double a1 = random.alpha(0.0, 0.5), a2 = random.alpha(0.0, 0.5);
    const IteratedDivisionModel model({a1, a2});
    const Vec2 x = random.point_in_disk(1.0);
    const auto xi = model.undistort(x);
    if (!xi) continue;
    const double r2 = x.squaredNorm(), d1 = 1.0 + a1 * r2;
    const Vec2 eq36 = x / (d1 + a2 / d1 * r2);
    const Vec2 eq37 = x / (1.0 + (a1 + a2) * r2 - a1 * a2 * r2 * r2 + a1 * a1 * a2 / d1 * r2 * r2 * r2);
    const double scale = 1e-14 * (1.0 + xi->norm()) / std::min(1.0, std::abs(d1 + a2 / d1 * r2));
    EXPECT_LT((*xi - eq36).norm(), scale);
    EXPECT_LT((*xi - eq37).norm(), scale);
  }
}

TEST(IteratedModel, Eq37ClassicalCoefficientsAgreeUpToTheX6Term) {
  // Dropping the x^6 term of Eq. 37 leaves xi = x / (1 + k1 x^2 + k2 x^4); the difference
  // is alpha1^2 alpha2 x^7 / (1 + alpha1 x^2) to leading order.
  RandomGeometry random(37);
  for (int i = 0; i < 2000; ++i) {
    const double a1 = random.alpha(0.05, 0.5), a2 = random.alpha(0.05, 0.5);
    const RadialCoefficients k = second_order_radial_coefficients(a1, a2);
    EXPECT_DOUBLE_EQ(k.k1, a1 + a2);
    EXPECT_DOUBLE_EQ(k.k2, -a1 * a2);
    const IteratedDivisionModel model({a1, a2});
    const Vec2 direction = random.unit_vector();
    for (double r : {0.2, 0.1, 0.05}) {
      const Vec2 x = r * direction;
      const Vec2 classical = x / (1.0 + k.k1 * r * r + k.k2 * std::pow(r, 4));
      const double difference = (*model.undistort(x) - classical).norm();
      const double leading = std::abs(a1 * a1 * a2) * std::pow(r, 7);
      // The ratio tends to 1 as r -> 0; at r <= 0.2 the next orders change it by < 20%.
      EXPECT_GT(difference / leading, 0.8) << r;
      EXPECT_LT(difference / leading, 1.25) << r;
    }
  }
}

TEST(IteratedModel, DomainViolationOfAnyStageIsReportedInvalid) {
  // distort: stage 2 (alpha 0.1) maps xi = 0.8 to |x_1| ~ 0.85, outside stage 1's domain
  // |x_1|^2 <= 1/(4 alpha_1) = 1/4.
  const IteratedDivisionModel model({1.0, 0.1});
  EXPECT_TRUE(DivisionModel(0.1).distort({0.8, 0.0}).has_value());
  EXPECT_FALSE(model.distort({0.8, 0.0}).has_value());
  EXPECT_TRUE(model.distort({0.3, 0.0}).has_value());
  // undistort: singular where some stage's input lies on its C_alpha.
  const IteratedDivisionModel barrel({-0.5, -1.0});
  // Stage 1 maps r to r / (1 - r^2/2); it reaches 1 (C_-1 of stage 2) at r = sqrt(3) - 1.
  EXPECT_FALSE(barrel.undistort({std::sqrt(3.0) - 1.0, 0.0}).has_value());
  EXPECT_FALSE(barrel.undistort({0.0, std::sqrt(2.0)}).has_value());  // C_-0.5 of stage 1
  EXPECT_TRUE(barrel.undistort({0.5, 0.0}).has_value());
  EXPECT_FALSE(barrel.undistort_is_invertible_at({0.9, 0.0}));  // beyond stage 2's C_alpha
  EXPECT_FALSE(model.undistort({NAN, 0.0}).has_value());
}

}  // namespace
}  // namespace divcam::model
