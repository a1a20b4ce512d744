// Eq. 5 (focal rescaling), Eq. 11-12 (the normal forms alpha = +-1) and Eq. 17 (the
// Poincare / Beltrami-Klein disks, Sec. 4.6).
#include <gtest/gtest.h>

#include <cmath>

#include "divcam/core/error.hpp"
#include "divcam/model/circle.hpp"
#include "divcam/model/division.hpp"
#include "divcam/model/scaled.hpp"
#include "random_geometry.hpp"

namespace divcam::model {
namespace {

using testing::RandomGeometry;

TEST(Scaled, Eq5FocalRescalingDescribesTheSameLens) {
  // Dividing sensor and scene coordinates by c (so that c becomes 1) keeps Eq. 3 with
  // alpha_hat = alpha c^2.
  RandomGeometry random(5);
  for (int i = 0; i < 5000; ++i) {
    const double alpha = random.alpha(0.0, 0.9), c = random.uniform(0.3, 3.0);
    const DivisionModel lens(alpha), rescaled(focal_rescaled_alpha(alpha, c));
    const Vec2 x = random.point_in_disk(1.0);
    const auto xi = lens.undistort(x);
    const auto xi_hat = rescaled.undistort(x / c);
    ASSERT_EQ(xi.has_value(), xi_hat.has_value());
    if (xi) {
      EXPECT_LT((*xi / c - *xi_hat).norm(), 1e-14 * (1.0 + xi->norm() / c));
    }
  }
  EXPECT_THROW(focal_rescaled_alpha(0.1, 0.0), Error);
  EXPECT_THROW(focal_rescaled_alpha(0.1, -1.0), Error);
  EXPECT_THROW(focal_rescaled_alpha(NAN, 1.0), Error);
}

TEST(Scaled, Eq11And12NormalFormsAreTheModelUpToScale) {
  RandomGeometry random(11);
  for (int i = 0; i < 5000; ++i) {
    const double alpha = random.alpha(0.01, 2.0);
    const DivisionModel lens(alpha);
    const ScaledForm form = scaled_form(alpha);
    const Vec2 x = random.point_in_disk(1.0);
    const auto xi = lens.undistort(x);
    const auto xi_bar = undistort_scaled(to_scaled(x, alpha), form);
    ASSERT_EQ(xi.has_value(), xi_bar.has_value());
    if (!xi) continue;
    // Rounding is amplified by 1/|1 + alpha x^2| near C_alpha (Eq. 3) and by
    // 1/|1 - alpha x^2| near the fold, where the square root of Eq. 6 vanishes.
    const double s = alpha * x.squaredNorm();
    const double conditioning = 1.0 / std::abs(1.0 + s) + 1.0 / std::abs(1.0 - s);
    EXPECT_LT((to_scaled(*xi, alpha) - *xi_bar).norm(), 1e-14 * conditioning * (1.0 + xi_bar->norm()));
    const auto x_bar = distort_scaled(*xi_bar, form);
    const auto x_back = lens.distort(*xi);
    ASSERT_EQ(x_bar.has_value(), x_back.has_value());
    if (x_bar) {
      EXPECT_LT((from_scaled(*x_bar, alpha) - *x_back).norm(), 1e-14 * conditioning * (1.0 + x_back->norm()));
    }
  }
}

TEST(Scaled, Eq12DomainsOfTheNormalForms) {
  // Pincushion: Eq. 12 right needs xi_bar^2 <= 1/4. Barrel: Eq. 12 left is singular on
  // the unit circle (C_-1).
  EXPECT_TRUE(distort_scaled({0.5, 0.0}, ScaledForm::pincushion).has_value());
  EXPECT_FALSE(distort_scaled({0.5 + 1e-12, 0.0}, ScaledForm::pincushion).has_value());
  EXPECT_TRUE(distort_scaled({1e8, 0.0}, ScaledForm::barrel).has_value());
  EXPECT_FALSE(undistort_scaled({0.6, 0.8}, ScaledForm::barrel).has_value());
  EXPECT_TRUE(undistort_scaled({0.6, 0.8}, ScaledForm::pincushion).has_value());
  EXPECT_THROW(scaled_form(0.0), Error);
  EXPECT_THROW(from_scaled({1.0, 0.0}, 0.0), Error);
  EXPECT_EQ(scaled_form(-0.1), ScaledForm::barrel);
}

// Eq. 17, written out from Richter-Gebert (2011, p. 480) independently of the model.
Vec2 poincare_to_klein(const Vec2& x_bar) { return 2.0 * x_bar / (1.0 + x_bar.squaredNorm()); }
Vec2 klein_to_poincare(const Vec2& xi_hat) { return xi_hat / (1.0 + std::sqrt(1.0 - xi_hat.squaredNorm())); }

TEST(Scaled, Eq17PoincareToBeltramiKleinIsThePincushionNormalForm) {
  // Eq. 17 agrees with Eq. 12 for alpha = 1 under xi_hat = 2 xi_bar.
  RandomGeometry random(17);
  for (int i = 0; i < 5000; ++i) {
    const Vec2 x_bar = random.point_in_disk(1.0);  // the Poincare disk
    EXPECT_LT((poincare_to_klein(x_bar) - 2.0 * *undistort_scaled(x_bar, ScaledForm::pincushion)).norm(), 1e-15);
    const Vec2 xi_hat = random.point_in_disk(1.0);  // the Beltrami-Klein disk
    EXPECT_LT((klein_to_poincare(xi_hat) - *distort_scaled(0.5 * xi_hat, ScaledForm::pincushion)).norm(), 1e-15);
  }
}

TEST(Scaled, Eq17KleinChordsBecomePoincareGeodesicsOrthogonalToTheRim) {
  // Hyperbolic lines are chords in the Klein disk and circles orthogonal to the unit
  // circle in the Poincare disk; through Eq. 12 the same holds for lines of a pincushion
  // lens and C_1 (Sec. 4.7).
  RandomGeometry random(170);
  for (int i = 0; i < 1000; ++i) {
    const Vec2 a = random.point_in_disk(1.0), b = random.point_in_disk(1.0);
    Vec2 p[3];
    for (int k = 0; k < 3; ++k) p[k] = klein_to_poincare(a + (0.2 + 0.3 * k) * (b - a));
    Mat2 m;
    m << 2.0 * (p[1] - p[0]).transpose(), 2.0 * (p[2] - p[0]).transpose();
    if (std::abs(m.determinant()) < 1e-6) continue;  // a chord through the center
    const Vec2 center = m.inverse() * Vec2(p[1].squaredNorm() - p[0].squaredNorm(), p[2].squaredNorm() - p[0].squaredNorm());
    const Circle geodesic{center, (p[0] - center).squaredNorm()};
    if (center.norm() > 1e3) continue;
    EXPECT_LT(*c_alpha_defect(geodesic, 1.0), 1e-8);
  }
}

}  // namespace
}  // namespace divcam::model
