// The edge locator against edges with exact truth: a straight step at any angle and
// sub-pixel offset, blurred by a Gaussian and integrated over each pixel's square
// (as a sensor does), both polarities, with the seed off the truth.
#include "divcam/calib/edge_locator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace divcam::calib {
namespace {

using model::Vec2;

constexpr double kDark = 40.0;
constexpr double kLight = 210.0;

// The pixel (u, v) integrates [u - 1/2, u + 1/2] x [v - 1/2, v + 1/2] of the blurred step
// whose light side is where normal . (p - origin) > 0 (16 x 16 point quadrature of a
// smooth integrand: below 1e-4 grey levels off for blur >= 0.3 px).
cv::Mat render_edge(const Vec2& origin, const Vec2& normal, double blur, int size = 72) {
  cv::Mat image(size, size, CV_8UC1);
  constexpr int kQuad = 16;
  for (int v = 0; v < size; ++v)
    for (int u = 0; u < size; ++u) {
      double sum = 0.0;
      for (int i = 0; i < kQuad; ++i)
        for (int j = 0; j < kQuad; ++j) {
          const Vec2 p(u - 0.5 + (i + 0.5) / kQuad, v - 0.5 + (j + 0.5) / kQuad);
          const double d = normal.dot(p - origin);
          sum += 0.5 * std::erfc(-d / (blur * std::numbers::sqrt2));
        }
      image.at<std::uint8_t>(v, u) = cv::saturate_cast<std::uint8_t>(kDark + (kLight - kDark) * sum / (kQuad * kQuad));
    }
  return image;
}

struct Bias {
  double mean = 0.0;
  double rms = 0.0;
  double width = 0.0;
  int found = 0;
};

// Locates the edge at points along it from seeds off the truth by up to `seed_error` px.
Bias measure(double blur, double angle_deg, bool flip, double seed_error, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.5, 0.5);
  const double angle = angle_deg * std::numbers::pi / 180.0;
  Vec2 normal(std::cos(angle), std::sin(angle));
  if (flip) normal = -normal;
  const Vec2 origin(36.0 + jitter(rng), 36.0 + jitter(rng));
  const cv::Mat image = render_edge(origin, normal, blur);
  const Vec2 along(-normal.y(), normal.x());
  Bias b;
  double sum = 0.0;
  double sum_sq = 0.0;
  double width = 0.0;
  for (int k = -12; k <= 12; ++k) {
    const Vec2 truth = origin + (k + jitter(rng)) * along;
    EdgeSearch search;
    search.seed = truth + 2.0 * seed_error * jitter(rng) * normal;
    search.normal = normal;
    search.uncertainty = seed_error + 0.5;
    search.reach_dark = search.reach_light = 14.0;
    const auto edge = locate_edge(image, search);
    if (!edge) continue;
    const double error = normal.dot(edge->position - truth);
    sum += error;
    sum_sq += error * error;
    width += edge->width;
    ++b.found;
  }
  if (b.found > 0) {
    b.mean = sum / b.found;
    b.rms = std::sqrt(sum_sq / b.found);
    b.width = width / b.found;
  }
  return b;
}

// Bias at most 0.02 px for blur 0.3-2.5 px, angles 0-90 degrees, both polarities, whatever
// the edge's position on the pixel grid. (Along an axis-aligned edge every point sees the
// same columns, so their 8-bit rounding, up to 0.017 px here, does not average out.)
TEST(EdgeLocator, UnbiasedForBlurredEdgesAtEveryAngle) {
  std::uint64_t seed = 1;
  for (double blur : {0.3, 0.5, 1.0, 1.5, 2.0, 2.5})
    for (double angle : {0.0, 10.0, 22.5, 45.0, 60.0, 80.0, 90.0})
      for (bool flip : {false, true}) {
        const Bias b = measure(blur, angle, flip, 1.0, ++seed);
        SCOPED_TRACE(testing::Message() << "blur " << blur << " angle " << angle << (flip ? " flipped" : ""));
        ASSERT_EQ(b.found, 25);
        EXPECT_LE(std::abs(b.mean), 0.02);
        EXPECT_LE(b.rms, 0.03);
      }
}

// The measured width follows the blur: the derivative's sigma is the blur combined with the
// pixel aperture (a box of variance about 1/12 px^2 across the edge) and the bilinear
// interpolation of the profile.
TEST(EdgeLocator, WidthFollowsTheBlur) {
  double previous = 0.0;
  for (double blur : {0.5, 1.0, 1.5, 2.0, 2.5}) {
    const Bias b = measure(blur, 30.0, false, 1.0, 7);
    ASSERT_EQ(b.found, 25);
    EXPECT_NEAR(b.width, std::sqrt(blur * blur + 0.25), 0.1 * blur + 0.1) << blur;
    EXPECT_GT(b.width, previous);
    previous = b.width;
  }
}

// A seed up to 3 px off, as the first prediction of a badly known lens gives, still finds
// the edge when the uncertainty says so.
TEST(EdgeLocator, FindsTheEdgeFromAFarSeed) {
  const Bias b = measure(1.5, 45.0, false, 3.0, 11);
  ASSERT_EQ(b.found, 25);
  EXPECT_LE(std::abs(b.mean), 0.02);
}

// A neighbouring transition of the other polarity closer than the window shrinks the window
// instead of entering it: the stripe's near edge is still found without bias where the
// stripe is wider than the blur.
TEST(EdgeLocator, NeighbouringTransitionBoundsTheWindow) {
  const Vec2 normal(1.0, 0.0);
  const double blur = 0.8;
  const double edge = 30.3;
  const double stripe = 6.0;  // light stripe, then dark again
  cv::Mat a = render_edge({edge, 0.0}, normal, blur);
  cv::Mat b = render_edge({edge + stripe, 0.0}, normal, blur);
  cv::Mat image;
  cv::subtract(a, b, image);
  image += kDark;
  EdgeSearch search;
  search.seed = {edge + 0.7, 36.0};
  search.normal = normal;
  search.reach_dark = 12.0;
  search.reach_light = stripe;
  const auto found = locate_edge(image, search);
  ASSERT_TRUE(found.has_value());
  EXPECT_NEAR(found->position.x(), edge, 0.02);
  EXPECT_NEAR(found->contrast, kLight - kDark, 10.0);
}

TEST(EdgeLocator, RefusesFlatAndOutOfImageSearches) {
  const cv::Mat flat(40, 40, CV_8UC1, cv::Scalar(128));
  EdgeSearch search;
  search.seed = {20.0, 20.0};
  search.normal = {1.0, 0.0};
  EXPECT_FALSE(locate_edge(flat, search).has_value());
  const cv::Mat image = render_edge({20.0, 0.0}, {1.0, 0.0}, 1.0, 40);
  search.seed = {1.0, 20.0};  // the dark side's reach leaves the image
  EXPECT_FALSE(locate_edge(image, search).has_value());
  search.seed = {20.2, 20.0};
  search.normal = {-1.0, 0.0};  // the wrong polarity: no rise along the normal
  EXPECT_FALSE(locate_edge(image, search).has_value());
}

}  // namespace
}  // namespace divcam::calib
