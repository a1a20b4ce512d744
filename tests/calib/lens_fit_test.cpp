// The joint lens fit on exact synthetic edge points: straight lines in the undistorted
// plane, distorted by Eq. 6 (or the inverse of Eq. 34, Eq. 35), with Gaussian noise and
// gross outliers. The fit must recover the parameters to within a few of its own
// reported sigmas, and the sigmas must be honest (normalised errors of order 1).
#include "divcam/calib/lens_fit.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>

#include "divcam/core/error.hpp"
#include "divcam/model/division.hpp"
#include "divcam/model/normalization.hpp"

namespace divcam::calib {
namespace {

constexpr int kWidth = 1280;
constexpr int kHeight = 720;

struct Truth {
  double alpha1 = 0.0;
  double alpha2 = 0.0;
  Vec2 center_px = Vec2::Zero();
};

// Eq. 35: xi -> x through the inverse steps, the last model step undone first.
std::optional<Vec2> distort(const Vec2& xi, const Truth& t) {
  const auto x1 = model::DivisionModel(t.alpha2).distort(xi);
  if (!x1) return std::nullopt;
  return model::DivisionModel(t.alpha1).distort(*x1);
}

// A board-like set of lines: a grid of horizontal and vertical lines in the undistorted
// plane (slightly rotated), sampled where their distorted image lies inside the frame.
std::vector<EdgeLine> make_lines(const Truth& truth, double noise_px, double outlier_fraction,
                                 std::mt19937& rng) {
  const model::Normalization norm(kWidth, kHeight, truth.center_px);
  std::normal_distribution<double> noise(0.0, noise_px);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double angle = 0.2 * (unit(rng) - 0.5);
  const Eigen::Rotation2Dd rotation(angle);
  std::vector<EdgeLine> lines;
  for (int axis = 0; axis < 2; ++axis) {
    for (int k = -4; k <= 4; ++k) {
      EdgeLine line;
      line.board_line = static_cast<int>(lines.size());
      const double offset = 0.11 * k + 0.02 * (unit(rng) - 0.5);
      for (double s = -1.2; s <= 1.2; s += 0.002) {
        const Vec2 local = axis == 0 ? Vec2(s, offset) : Vec2(offset, s);
        const auto x = distort(rotation * local, truth);
        if (!x) continue;
        Vec2 pixel = norm.to_pixel(*x);
        if (pixel.x() < 0 || pixel.y() < 0 || pixel.x() > kWidth - 1 || pixel.y() > kHeight - 1) continue;
        pixel += Vec2(noise(rng), noise(rng));
        if (unit(rng) < outlier_fraction) pixel += Vec2(5.0 + 10.0 * unit(rng), 5.0 * unit(rng));
        line.points.push_back(pixel);
      }
      if (line.points.size() >= 3) lines.push_back(std::move(line));
    }
  }
  return lines;
}

TEST(LensFit, RecoversAlphaWithHonestSigma_Eq3) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> alpha_range(-0.4, 0.2);
  double sum_sq_normalised = 0.0;
  const int trials = 12;
  for (int trial = 0; trial < trials; ++trial) {
    const Truth truth{alpha_range(rng)};
    const auto lines = make_lines(truth, 0.1, 0.0, rng);
    const LensFit fit = fit_lens(lines, kWidth, kHeight, {}, {});
    EXPECT_NEAR(fit.lens.alpha, truth.alpha1, 5.0 * fit.alpha_sigma) << "alpha " << truth.alpha1;
    EXPECT_LT(fit.alpha_sigma, 2e-4);
    EXPECT_NEAR(fit.rms_px, 0.1, 0.01);  // the normal component of 0.1 px noise per axis
    const double z = (fit.lens.alpha - truth.alpha1) / fit.alpha_sigma;
    sum_sq_normalised += z * z;
  }
  // The reported sigma is honest: the mean squared normalised error is about 1.
  EXPECT_LT(sum_sq_normalised / trials, 3.0);
  EXPECT_GT(sum_sq_normalised / trials, 0.1);
}

TEST(LensFit, ResidualsAreDistancesToTheArc) {
  // Exact points: every residual vanishes at the true lens, and a point moved by d px
  // along the arc's normal has residual d (the geometric distance).
  std::mt19937 rng(3);
  const Truth truth{-0.3};
  auto lines = make_lines(truth, 0.0, 0.0, rng);
  const LensFit exact = fit_lens(lines, kWidth, kHeight, {truth.alpha1}, {});
  EXPECT_LT(exact.rms_px, 1e-6);
  EXPECT_NEAR(exact.lens.alpha, truth.alpha1, 1e-7);
  // Move one point 0.5 px along the local normal (from its neighbours).
  auto& pts = lines[0].points;
  const std::size_t i = pts.size() / 2;
  const Vec2 tangent = (pts[i + 1] - pts[i - 1]).normalized();
  const Vec2 normal(-tangent.y(), tangent.x());
  pts[i] += 0.5 * normal;
  const LensFit held = fit_lens(lines, kWidth, kHeight, {truth.alpha1}, {.alpha = false});
  EXPECT_NEAR(std::abs(held.lines[0].residuals_px[i]), 0.5, 0.01);
}

TEST(LensFit, RejectsGrossOutliers) {
  std::mt19937 rng(5);
  for (double alpha : {-0.35, 0.15}) {
    const Truth truth{alpha};
    const auto lines = make_lines(truth, 0.1, 0.05, rng);
    const LensFit fit = fit_lens(lines, kWidth, kHeight, {}, {});
    EXPECT_NEAR(fit.lens.alpha, alpha, 1e-3);
    EXPECT_LT(fit.inliers, fit.points * 0.97);  // the 5% outliers are out
    EXPECT_LT(fit.rms_px, 0.2);
  }
}

TEST(LensFit, EstimatesTheDistortionCenter) {
  std::mt19937 rng(8);
  const Truth truth{-0.3, 0.0, {6.0, -4.0}};
  const auto lines = make_lines(truth, 0.05, 0.0, rng);
  const LensFit fit = fit_lens(lines, kWidth, kHeight, {}, {.center = true});
  EXPECT_NEAR(fit.lens.center_px.x(), truth.center_px.x(), 5.0 * fit.center_sigma_px.x() + 0.05);
  EXPECT_NEAR(fit.lens.center_px.y(), truth.center_px.y(), 5.0 * fit.center_sigma_px.y() + 0.05);
  EXPECT_NEAR(fit.lens.alpha, truth.alpha1, 5.0 * fit.alpha_sigma);
  // Without the center the same data leave a systematic residual.
  const LensFit centered = fit_lens(lines, kWidth, kHeight, {}, {});
  EXPECT_GT(centered.rms_px, fit.rms_px * 1.2);
}

TEST(LensFit, IteratedModelRecoversBothParameters_Eq34) {
  std::mt19937 rng(9);
  const Truth truth{-0.25, 0.08};
  const auto lines = make_lines(truth, 0.05, 0.0, rng);
  const LensFit one = fit_lens(lines, kWidth, kHeight, {}, {});
  const LensFit two = fit_lens(lines, kWidth, kHeight, one.lens, {.alpha2 = true});
  EXPECT_NEAR(two.lens.alpha, truth.alpha1, 5.0 * two.alpha_sigma + 1e-4);
  EXPECT_NEAR(two.lens.alpha2, truth.alpha2, 5.0 * two.alpha2_sigma + 1e-4);
  EXPECT_LT(two.rms_px, one.rms_px);
}

TEST(LensFit, VoteOfCircleFitsIsClose_Sec42) {
  std::mt19937 rng(12);
  for (double alpha : {-0.4, -0.1, 0.1, 0.2}) {
    const auto lines = make_lines({alpha}, 0.05, 0.0, rng);
    EXPECT_NEAR(vote_alpha(lines, kWidth, kHeight), alpha, 0.02) << alpha;
  }
}

TEST(LensFit, StraightLinesThroughTheCenterLeaveAlphaUndetermined) {
  // Lines through the distortion center are not bent by any alpha (Sec. 4.2): the fit
  // must report an unbounded (or huge) sigma rather than a confident number.
  std::vector<EdgeLine> lines(2);
  for (int i = -300; i <= 300; i += 3) {
    lines[0].points.emplace_back(639.5 + i, 359.5);
    lines[1].points.emplace_back(639.5, 359.5 + 0.5 * i);
  }
  const LensFit fit = fit_lens(lines, kWidth, kHeight, {}, {});
  EXPECT_GT(fit.alpha_sigma, 1.0);
}

TEST(LensFit, RefusesEmptyAndTinyLines) {
  EXPECT_THROW(fit_lens({}, kWidth, kHeight, {}, {}), Error);
  std::vector<EdgeLine> lines(1);
  lines[0].points = {{1, 1}, {2, 2}};
  EXPECT_THROW(fit_lens(lines, kWidth, kHeight, {}, {}), Error);
}

}  // namespace
}  // namespace divcam::calib
