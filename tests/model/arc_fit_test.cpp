// The constrained arc fit (Eq. 29 as the scene line through undistorted points, with
// alpha known): exact recovery, first-order covariance, and against naive fits.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "divcam/core/error.hpp"
#include "divcam/model/arc_fit.hpp"
#include "divcam/model/circle.hpp"
#include "divcam/model/division.hpp"
#include "random_geometry.hpp"

namespace divcam::model {
namespace {

using testing::point_on_line;
using testing::projective_angle;
using testing::RandomGeometry;

struct Arc {
  DivisionModel lens;
  Vec3 line;
  std::vector<Vec2> points;  // noise-free distorted points of the line
};

// `count` distorted points of a random scene line at `distance` from the origin, over a
// stretch of scene length `length` (shortened to fit) inside the sensor disk |x| < 1.
Arc random_arc(RandomGeometry& random, double alpha, double distance, double length, int count) {
  Arc arc{DivisionModel(alpha), random.scene_line(distance), {}};
  // |x| = 1 undistorts to 1/(1 + alpha) (Eq. 3, monotone there for |alpha| < 1).
  const double visible = 0.98 / (1.0 + alpha);
  const double half_chord = std::sqrt(visible * visible - distance * distance);
  length = std::min(length, 1.8 * half_chord);
  const double start = random.uniform(-half_chord, half_chord - length);
  for (int i = 0; i < count; ++i) {
    arc.points.push_back(*arc.lens.distort(point_on_line(arc.line, start + length * i / (count - 1))));
  }
  return arc;
}

std::vector<Vec2> with_noise(RandomGeometry& random, const std::vector<Vec2>& points, double sigma) {
  std::vector<Vec2> out = points;
  for (auto& p : out) p += Vec2(random.normal(sigma), random.normal(sigma));
  return out;
}

TEST(ArcFit, Eq29ExactPointsRecoverTheSceneLineAndItsCenter) {
  RandomGeometry random(29);
  for (int trial = 0; trial < 500; ++trial) {
    const double alpha = trial % 10 == 0 ? 0.0 : random.alpha(0.01, 0.9);
    // Distances down to 1e-7: centers up to ~1e7 away, and exactly through the origin.
    const double distance = trial % 7 == 0 ? 0.0 : std::pow(10.0, random.uniform(-7.0, -0.4));
    const Arc arc = random_arc(random, alpha, distance, random.uniform(0.05, 1.0), 40);
    const auto fit = fit_arc(arc.points, alpha);
    ASSERT_TRUE(fit.has_value());
    EXPECT_LT(projective_angle(fit->line, arc.line), 1e-10);
    EXPECT_LT(projective_angle(fit->center, circle_center_of_line(arc.line, alpha)), 1e-10);
    for (double d : fit->residuals) EXPECT_LT(std::abs(d), 1e-12);
    EXPECT_LT(fit->sigma, 1e-12);
  }
}

TEST(ArcFit, CovarianceMatchesTheSpreadOfNoisyFits) {
  // The Mahalanobis distance of the true line under the reported covariance (rank 2)
  // must be chi-square with 2 degrees of freedom: mean 2.
  RandomGeometry random(290);
  for (int geometry = 0; geometry < 4; ++geometry) {
    const double alpha = geometry == 0 ? 0.0 : random.alpha(0.05, 0.5);
    const double distance = geometry == 1 ? 1e-6 : random.uniform(0.05, 0.5);
    const Arc arc = random_arc(random, alpha, distance, random.uniform(0.2, 0.8), 100);
    const double noise = 3e-4;
    const Vec3 truth = arc.line.normalized();
    double mean_mahalanobis = 0.0, mean_sigma = 0.0;
    const int runs = 300;
    for (int run = 0; run < runs; ++run) {
      const auto fit = fit_arc(with_noise(random, arc.points, noise), alpha);
      ASSERT_TRUE(fit.has_value());
      const Vec3 aligned = truth.dot(fit->line) < 0.0 ? Vec3(-truth) : truth;
      const Vec3 error = aligned - fit->line;
      const Eigen::CompleteOrthogonalDecomposition<Mat3> inverse(fit->line_covariance);
      mean_mahalanobis += error.dot(inverse.pseudoInverse() * error) / runs;
      mean_sigma += fit->sigma / runs;
    }
    // The mean of 300 chi-square(2) draws has a standard deviation of 0.115.
    EXPECT_NEAR(mean_mahalanobis, 2.0, 0.35) << "geometry " << geometry;
    EXPECT_NEAR(mean_sigma, noise, 0.05 * noise);
  }
}

// Naive baseline 1: a free algebraic circle fit (Kasa), ignoring alpha.
Circle kasa_fit(const std::vector<Vec2>& points) {
  Eigen::MatrixXd a(points.size(), 3);
  Eigen::VectorXd b(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    a.row(i) << points[i].x(), points[i].y(), 1.0;
    b(i) = -points[i].squaredNorm();
  }
  const Vec3 p = a.colPivHouseholderQr().solve(b);
  const Vec2 m = -0.5 * p.head<2>();
  return {m, m.squaredNorm() - p(2)};
}

// Naive baseline 2: undistort the points (Eq. 3), then an orthogonal-regression line fit.
Vec3 undistorted_line_fit(const std::vector<Vec2>& points, const DivisionModel& lens) {
  std::vector<Vec2> xi;
  Vec2 mean = Vec2::Zero();
  for (const auto& p : points) {
    xi.push_back(*lens.undistort(p));
    mean += xi.back() / points.size();
  }
  Mat2 scatter = Mat2::Zero();
  for (const auto& p : xi) scatter += (p - mean) * (p - mean).transpose();
  const Vec2 normal = Eigen::SelfAdjointEigenSolver<Mat2>(scatter).eigenvectors().col(0);
  return {normal.x(), normal.y(), -normal.dot(mean)};
}

TEST(ArcFit, BeatsAFreeCircleFitAndMatchesUndistortThenFitLine) {
  // Error measure: the RMS distance of the noise-free arc, extended by half its length on
  // both sides (rails are extrapolated), to the fitted curve.
  RandomGeometry random(291);
  double constrained = 0.0, kasa = 0.0, undistorted = 0.0;
  const int trials = 300;
  for (int trial = 0; trial < trials; ++trial) {
    const double alpha = random.alpha(0.05, 0.4);
    const Arc arc = random_arc(random, alpha, random.uniform(0.05, 0.6), 0.3, 100);
    const auto noisy = with_noise(random, arc.points, 5e-4);
    const auto fit = fit_arc(noisy, alpha);
    ASSERT_TRUE(fit.has_value());
    const Circle free = kasa_fit(noisy);
    const Vec3 naive = undistorted_line_fit(noisy, arc.lens);
    double sum_constrained = 0.0, sum_kasa = 0.0, sum_undistorted = 0.0;
    int count = 0;
    const Vec2 ends[2] = {*arc.lens.undistort(arc.points.front()), *arc.lens.undistort(arc.points.back())};
    for (double t = -0.5; t <= 1.5; t += 0.05) {
      const auto x = arc.lens.distort(ends[0] + t * (ends[1] - ends[0]));
      if (!x) continue;
      sum_constrained += std::pow(*signed_distance_to_distorted_line(fit->line, alpha, *x), 2);
      sum_kasa += std::pow((*x - free.center).norm() - std::sqrt(free.radius_squared), 2);
      sum_undistorted += std::pow(*signed_distance_to_distorted_line(naive, alpha, *x), 2);
      ++count;
    }
    constrained += std::sqrt(sum_constrained / count) / trials;
    kasa += std::sqrt(sum_kasa / count) / trials;
    undistorted += std::sqrt(sum_undistorted / count) / trials;
  }
  EXPECT_LT(constrained, 0.5 * kasa);
  EXPECT_LT(constrained, 1.02 * undistorted);
  RecordProperty("mean_rms_constrained", std::to_string(constrained));
  RecordProperty("mean_rms_kasa", std::to_string(kasa));
  RecordProperty("mean_rms_undistort_line", std::to_string(undistorted));
}

TEST(ArcFit, AlphaZeroIsTheOrthogonalRegressionLineFit) {
  RandomGeometry random(292);
  const DivisionModel identity(0.0);
  for (int trial = 0; trial < 300; ++trial) {
    const Arc arc = random_arc(random, 0.0, random.uniform(0.0, 0.8), random.uniform(0.05, 1.0), 30);
    const auto noisy = with_noise(random, arc.points, 1e-3);
    const auto fit = fit_arc(noisy, 0.0);
    ASSERT_TRUE(fit.has_value());
    EXPECT_LT(projective_angle(fit->line, undistorted_line_fit(noisy, identity)), 1e-10);
    EXPECT_EQ(fit->center.z(), 0.0);  // every center at infinity for alpha = 0
  }
}

TEST(ArcFit, WeightsActAsRepeatedPointsAndZeroWeightsIgnoreOutliers) {
  RandomGeometry random(293);
  for (int trial = 0; trial < 100; ++trial) {
    const double alpha = random.alpha(0.05, 0.5);
    const Arc arc = random_arc(random, alpha, random.uniform(0.05, 0.5), 0.5, 30);
    auto noisy = with_noise(random, arc.points, 1e-3);
    const auto clean = fit_arc(noisy, alpha);
    // A gross outlier with weight zero changes nothing.
    auto with_outlier = noisy;
    with_outlier.push_back({0.3, -0.2});
    std::vector<double> weights(with_outlier.size(), 1.0);
    weights.back() = 0.0;
    const auto ignored = fit_arc(with_outlier, alpha, weights);
    ASSERT_TRUE(clean && ignored);
    EXPECT_LT(projective_angle(clean->line, ignored->line), 1e-12);
    EXPECT_NEAR(clean->sigma, ignored->sigma, 1e-12);
    // Weight 2 on a point is that point given twice.
    std::vector<double> doubled(noisy.size(), 1.0);
    doubled[0] = 2.0;
    auto repeated = noisy;
    repeated.push_back(noisy[0]);
    EXPECT_LT(projective_angle(fit_arc(noisy, alpha, doubled)->line, fit_arc(repeated, alpha)->line), 1e-12);
  }
}

TEST(ArcFit, ResidualsAreTheSignedDistancesOfThePoints) {
  RandomGeometry random(294);
  const double alpha = -0.3;
  const Arc arc = random_arc(random, alpha, 0.3, 0.6, 50);
  const auto noisy = with_noise(random, arc.points, 1e-3);
  const auto fit = fit_arc(noisy, alpha);
  ASSERT_TRUE(fit.has_value());
  double squares = 0.0;
  for (std::size_t i = 0; i < noisy.size(); ++i) {
    EXPECT_DOUBLE_EQ(fit->residuals[i], *signed_distance_to_distorted_line(fit->line, alpha, noisy[i]));
    squares += fit->residuals[i] * fit->residuals[i];
  }
  EXPECT_DOUBLE_EQ(fit->sigma, std::sqrt(squares / (noisy.size() - 2)));
  EXPECT_NEAR(fit->sigma, 1e-3, 3e-4);
}

TEST(ArcFit, InvalidInputThrowsWithAReason) {
  const std::vector<Vec2> two{{0.1, 0.1}, {0.2, 0.1}};
  const std::vector<Vec2> three{{0.1, 0.1}, {0.2, 0.1}, {0.3, 0.1}};
  EXPECT_THROW(fit_arc(two, 0.1), Error);
  EXPECT_THROW(fit_arc(three, NAN), Error);
  const std::vector<double> short_weights{1.0, 1.0};
  EXPECT_THROW(fit_arc(three, 0.1, short_weights), Error);
  const std::vector<double> negative{1.0, -1.0, 1.0};
  EXPECT_THROW(fit_arc(three, 0.1, negative), Error);
  const std::vector<Vec2> nan_point{{0.1, 0.1}, {NAN, 0.1}, {0.3, 0.1}};
  EXPECT_THROW(fit_arc(nan_point, 0.1), Error);
  try {
    fit_arc(two, 0.1);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("got 2"), std::string::npos) << e.what();
  }
}

TEST(ArcFit, DegeneratePointsGiveNoArc) {
  // One distinct point (repeated, or the only one with weight) leaves the line free.
  const std::vector<Vec2> same(5, Vec2(0.2, -0.1));
  EXPECT_FALSE(fit_arc(same, -0.2).has_value());
  const std::vector<Vec2> three{{0.1, 0.1}, {0.2, 0.1}, {0.3, 0.4}};
  const std::vector<double> one_weighted{0.0, 1.0, 0.0};
  EXPECT_FALSE(fit_arc(three, -0.2, one_weighted).has_value());
  // Two weighted points fix the arc but leave no redundancy: sigma is reported 0.
  const std::vector<double> two_weighted{1.0, 1.0, 0.0};
  const auto exact = fit_arc(three, -0.2, two_weighted);
  ASSERT_TRUE(exact.has_value());
  EXPECT_EQ(exact->sigma, 0.0);
  EXPECT_LT(std::abs(exact->residuals[0]), 1e-14);
  EXPECT_LT(std::abs(exact->residuals[1]), 1e-14);
}

}  // namespace
}  // namespace divcam::model
