// The allocation-free pieces of the rail pipeline against their references: the moment
// form of the Eq. 29 fit against model::fit_arc (the SVD of the equations), and the ridge
// detector's smoothing and gradients against cv::GaussianBlur and cv::Sobel.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "divcam/model/arc_fit.hpp"
#include "divcam/model/division.hpp"
#include "moment_fit.hpp"
#include "ridge_detector.hpp"

namespace divcam::rails {
namespace {

using model::Vec2;
using model::Vec3;

TEST(MomentFit, AgreesWithTheSvdFitOfEq29) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> angle(-3.1, 3.1), offset(-0.6, 0.6), alpha_dist(-0.35, 0.1),
      start(-2.0, 0.5), length(0.05, 1.5);
  std::normal_distribution<double> noise(0.0, 4e-4);
  int compared = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const double alpha = alpha_dist(rng), theta = angle(rng);
    const Vec3 truth(std::cos(theta), std::sin(theta), offset(rng));
    const Vec2 normal = truth.head<2>(), foot = -truth.z() * normal, along(-normal.y(), normal.x());
    const model::DivisionModel lens(alpha);
    std::vector<Vec2> x;
    const double t0 = start(rng), t1 = t0 + length(rng);
    for (double t = t0; t <= t1; t += (t1 - t0) / 300.0)
      if (const auto p = lens.distort(foot + t * along); p && p->norm() < 1.2) x.push_back(*p + noise(rng) * normal);
    if (x.size() < 20) continue;
    const auto reference = model::fit_arc(x, alpha);
    const auto fit = fit_arc_moments(x, alpha);
    ASSERT_EQ(reference.has_value(), fit.has_value()) << "trial " << trial;
    if (!fit) continue;
    ++compared;
    Vec3 expected = reference->line / reference->line.head<2>().norm();
    if (expected.dot(fit->line) < 0) expected = -expected;
    EXPECT_LT((fit->line - expected).norm(), 1e-9) << "trial " << trial;
    const double scale = reference->line.head<2>().squaredNorm();
    const model::Mat3 covariance = reference->line_covariance / scale;
    EXPECT_LT((fit->line_covariance - covariance).norm(), 1e-6 * covariance.norm()) << "trial " << trial;
    EXPECT_NEAR(fit->sigma, reference->sigma, 1e-9 * reference->sigma + 1e-15);
  }
  EXPECT_GT(compared, 150);
}

TEST(MomentFit, ExactPointsGiveTheLineAndDegenerateInputNothing) {
  const double alpha = -0.2;
  const Vec3 truth(0.6, 0.8, -0.3);
  const model::DivisionModel lens(alpha);
  std::vector<Vec2> x;
  for (double t = -0.5; t <= 0.5; t += 0.01) x.push_back(*lens.distort(Vec2(0.18, 0.24) + t * Vec2(-0.8, 0.6)));
  const auto fit = fit_arc_moments(x, alpha);
  ASSERT_TRUE(fit);
  EXPECT_LT(std::min((fit->line - truth).norm(), (fit->line + truth).norm()), 1e-9);
  EXPECT_FALSE(fit_arc_moments(std::span(x).first(2), alpha)) << "two points";
  const std::vector<Vec2> same(10, Vec2(0.1, 0.2));
  EXPECT_FALSE(fit_arc_moments(same, alpha)) << "one point repeated";
}

TEST(RidgeDetector, SmoothingAndGradientsAreOpenCVs) {
  cv::Mat grey(90, 130, CV_8UC1);
  cv::randu(grey, 0, 256);
  cv::GaussianBlur(grey, grey, cv::Size(), 1.5);  // some structure besides noise
  for (const double sigma : {0.0, 1.0, 2.3}) {
    RidgeDetector detector(RidgeOptions{.blur_sigma_px = sigma});
    std::vector<RidgePoint> points;
    detector.detect(grey, cv::Mat(), points);
    cv::Mat smoothed, gx, gy;
    grey.convertTo(smoothed, CV_32F);
    if (sigma > 0.0) cv::GaussianBlur(smoothed, smoothed, cv::Size(), sigma);
    cv::Sobel(smoothed, gx, CV_32F, 1, 0, 3, 0.125);
    cv::Sobel(smoothed, gy, CV_32F, 0, 1, 3, 0.125);
    EXPECT_EQ(detector.first_row(), 0);
    EXPECT_EQ(detector.end_row(), grey.rows);
    EXPECT_LT(cv::norm(detector.smoothed(), smoothed, cv::NORM_INF), 1e-3) << "sigma " << sigma;
    EXPECT_LT(cv::norm(detector.gradient_x(), gx, cv::NORM_INF), 1e-3) << "sigma " << sigma;
    EXPECT_LT(cv::norm(detector.gradient_y(), gy, cv::NORM_INF), 1e-3) << "sigma " << sigma;
  }
}

TEST(RidgeDetector, AMaskLimitsTheFilteredRowsToItsReach) {
  cv::Mat grey(200, 100, CV_8UC1, cv::Scalar(50));
  cv::line(grey, {50, 0}, {50, 199}, cv::Scalar(200), 5);  // a vertical bright strip
  cv::Mat mask = cv::Mat::zeros(grey.size(), CV_8UC1);
  mask.rowRange(100, 110).setTo(255);
  RidgeDetector detector(RidgeOptions{.max_width_px = 20.0});
  std::vector<RidgePoint> points;
  detector.detect(grey, mask, points);
  EXPECT_EQ(detector.first_row(), 100 - 24);
  EXPECT_EQ(detector.end_row(), 110 + 24);
  ASSERT_FALSE(points.empty());
  for (const RidgePoint& p : points) {
    EXPECT_GE(p.pixel.y(), 99.5);
    EXPECT_LE(p.pixel.y(), 109.5);
    EXPECT_NEAR(p.pixel.x(), 50.0, 0.6);
  }
  detector.detect(grey, cv::Mat::zeros(grey.size(), CV_8UC1), points);
  EXPECT_TRUE(points.empty()) << "an empty mask finds nothing";
}

}  // namespace
}  // namespace divcam::rails
