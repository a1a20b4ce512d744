// alpha from the rails and sleepers themselves (no calibration), on rendered scenes with
// a known division lens: the estimate against the true alpha, and the track distance of
// Eq. 28 measured with the estimate against the true distance.
#include <gtest/gtest.h>

#include <cmath>

#include "divcam/core/error.hpp"
#include "divcam/rails/alpha_estimate.hpp"
#include "divcam/synth/rails_scene.hpp"

namespace divcam::rails {
namespace {

struct Case {
  bool pole;
  double alpha, distance;
  // |alpha estimate - alpha| allowed. Eq. 28 needs alpha to ~0.07 for 3 cm here (d moves
  // by 0.2-0.4 m per unit of alpha in these views). In the pole view the rails cross the
  // frame off-center and bend strongly: a few 1e-4 are reached, 2e-3 allowed. In the cab
  // view the rails converge at the center, where lines bend least, and the ridge centers
  // of the narrowing rail heads bend a little themselves: up to 0.016 seen, 0.03 allowed.
  double tolerance;
};

class AlphaEstimation : public ::testing::TestWithParam<Case> {};

TEST_P(AlphaEstimation, FindsTheLensAndTheDistanceWithinThreeCentimetres) {
  const Case c = GetParam();
  synth::Camera camera;
  camera.lens = synth::DivisionLens{c.alpha};
  synth::RailsSpec spec;
  spec.track_distance = c.distance;
  synth::Effects effects;
  effects.noise_sigma = 2.0;
  effects.seed = 70;
  const cv::Mat image =
      synth::render_rails(camera, spec, c.pole ? synth::RailsView::pole() : synth::RailsView::cab(), effects).image;
  const AlphaEstimate estimate = estimate_alpha(image, camera.normalization());
  EXPECT_NEAR(estimate.alpha, c.alpha, c.tolerance);
  EXPECT_GT(estimate.sigma, 0.0);
  EXPECT_LT(estimate.sigma, c.tolerance) << "sigma says the estimate is usable";
  EXPECT_GE(estimate.lines, 4);
  EXPECT_LT(estimate.rms_px, 1.0);

  RailMeter meter(camera.normalization(), estimate.alpha);
  const Measurement m = meter.measure(image);
  ASSERT_TRUE(m.ok) << "flags " << m.flags;
  EXPECT_NEAR(m.distance_m, c.distance, 0.03);
}

INSTANTIATE_TEST_SUITE_P(RenderedScenes, AlphaEstimation,
                         ::testing::Values(Case{false, -0.35, 3.8, 0.03}, Case{false, 0.0, 5.5, 0.03},
                                           Case{true, -0.2, 4.5, 0.002}, Case{true, -0.08, 6.0, 0.002}));

// Several frames of one lens, the camera moving along the track: the combined alpha is
// as close as the single frames', and frames without lines are left out, not an error.
TEST(AlphaEstimationFrames, CombinesTheFramesAndSkipsThoseWithoutLines) {
  synth::Camera camera;
  camera.lens = synth::DivisionLens{-0.2};
  std::vector<cv::Mat> frames;
  for (int k = 0; k < 4; ++k) {
    synth::RailsView view = synth::RailsView::pole();
    view.along = 1.7 * k;
    view.yaw += 0.02 * k;
    synth::Effects effects;
    effects.noise_sigma = 2.0;
    effects.seed = 80 + k;
    frames.push_back(synth::render_rails(camera, {}, view, effects).image);
  }
  cv::Mat noise(frames[0].size(), CV_8UC1);
  cv::randn(noise, 100, 20);
  frames.push_back(noise);
  const AlphaEstimate estimate = estimate_alpha(frames, camera.normalization());
  EXPECT_EQ(estimate.frames, 4) << "the noise frame has no lines";
  EXPECT_NEAR(estimate.alpha, -0.2, 0.002);
  EXPECT_GT(estimate.sigma, 0.0);
  EXPECT_LT(estimate.sigma, 0.002);
  EXPECT_GE(estimate.lines, 16);
  try {
    estimate_alpha(std::vector<cv::Mat>{noise, noise}, camera.normalization());
    FAIL() << "no frame with lines, no alpha";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("none of the 2 frames"), std::string::npos) << e.what();
  }
}

TEST(AlphaEstimationInput, AFrameWithoutLinesIsAClearError) {
  cv::Mat noise(360, 640, CV_8UC1);
  cv::randn(noise, 100, 20);
  try {
    estimate_alpha(noise, model::Normalization(640, 360));
    FAIL() << "no lines, no alpha";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("straight lines"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace divcam::rails
