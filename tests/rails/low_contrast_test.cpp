// low_contrast: a frame without four rails says why when its ground spans too few grey
// levels for a rail head to stand out (a night frame, an underexposed or fogged one).
#include <gtest/gtest.h>

#include <algorithm>

#include "divcam/rails/rail_meter.hpp"
#include "divcam/synth/rails_scene.hpp"
#include "cab_scene.hpp"

namespace divcam::rails {
namespace {

constexpr double kAlpha = -0.2;

synth::RailsRendering render() {
  const synth::Camera cam = cab_camera(640, 368, kAlpha);
  synth::RailsSpec spec;
  spec.tracks = {0.0, 4.5};
  synth::Effects effects;
  effects.noise_sigma = 2.0;
  effects.blur_sigma = 1.0;
  return synth::render_rails(cam, spec, synth::RailsView::cab(), effects);
}

Measurement measure(const cv::Mat& grey) {
  RailMeter meter(model::Normalization(grey.cols, grey.rows), kAlpha);
  return meter.measure(grey);
}

TEST(LowContrast, ADarkFrameSaysItIsTooDarkAndAWellLitOneMeasures) {
  const synth::RailsRendering scene = render();
  const Measurement lit = measure(scene.image);
  ASSERT_TRUE(lit.ok) << "flags " << lit.flags;
  EXPECT_FALSE(lit.flags & kLowContrast);

  // The same scene at a twelfth of the light: the rail heads lie within a few grey levels of the ballast.
  cv::Mat night;
  scene.image.convertTo(night, CV_8U, 1.0 / 12.0, 2.0);
  const Measurement dark = measure(night);
  EXPECT_FALSE(dark.ok) << "d = " << dark.distance_m;
  EXPECT_TRUE(dark.flags & kFewerThanFourRails);
  EXPECT_TRUE(dark.flags & kLowContrast) << "flags " << dark.flags;
  const std::vector<std::string> names = flag_names(dark.flags);
  EXPECT_NE(std::find(names.begin(), names.end(), "low_contrast"), names.end());
}

TEST(LowContrast, AFrameWithTexturedGroundButNoRailsIsNotLowContrast) {
  // Ballast texture and noise over the whole frame, no lines: rails are missing, not the light.
  cv::Mat ground(368, 640, CV_8U);
  cv::randu(ground, 40, 200);
  const Measurement m = measure(ground);
  EXPECT_FALSE(m.ok);
  EXPECT_TRUE(m.flags & kFewerThanFourRails);
  EXPECT_FALSE(m.flags & kLowContrast) << "flags " << m.flags;
}

}  // namespace
}  // namespace divcam::rails
