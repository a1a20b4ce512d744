// low_contrast: an underexposed frame still measures, its ridge threshold scaled to its
// ground's contrast; a frame without four rails says why when its ground spans too few grey
// levels for a rail head to stand out (a night frame, a fogged one).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "divcam/rails/rail_meter.hpp"
#include "divcam/synth/rails_scene.hpp"
#include "cab_scene.hpp"

namespace divcam::rails {
namespace {

constexpr double kAlpha = -0.2;

constexpr double kDistance = 4.5;

// The cab view of two tracks kDistance apart, `along` metres down the line, with what a
// real camera adds: blur, noise and (if given) a JPEG round trip.
synth::RailsRendering render(double exposure = 1.0, double along = 0.0, int jpeg_quality = 0) {
  const synth::Camera cam = cab_camera(640, 368, kAlpha);
  synth::RailsSpec spec;
  spec.tracks = {0.0, kDistance};
  synth::RailsView view = synth::RailsView::cab();
  view.along = along;
  synth::Effects effects = camera_effects(1.0, 2.0, jpeg_quality);
  effects.exposure = exposure;
  return synth::render_rails(cam, spec, view, effects);
}

Measurement measure(const cv::Mat& grey) {
  RailMeter meter(model::Normalization(grey.cols, grey.rows), kAlpha);
  return meter.measure(grey);
}

TEST(LowContrast, ANightFrameSaysItIsTooDarkAndAWellLitOneMeasures) {
  const synth::RailsRendering scene = render();
  const Measurement lit = measure(scene.image);
  ASSERT_TRUE(lit.ok) << "flags " << lit.flags;
  EXPECT_FALSE(lit.flags & kLowContrast);

  // The same scene at a fortieth of the light: the rail heads lie two or three grey levels
  // above the ballast, the ground spans fewer than the meter scales its threshold down to.
  cv::Mat night;
  scene.image.convertTo(night, CV_8U, 1.0 / 40.0, 2.0);
  const Measurement dark = measure(night);
  EXPECT_FALSE(dark.ok) << "d = " << dark.distance_m;
  EXPECT_TRUE(dark.flags & kFewerThanFourRails);
  EXPECT_TRUE(dark.flags & kLowContrast) << "flags " << dark.flags;
  const std::vector<std::string> names = flag_names(dark.flags);
  EXPECT_NE(std::find(names.begin(), names.end(), "low_contrast"), names.end());
}

TEST(LowContrast, AnUnderexposedFrameMeasuresLikeAWellLitOne) {
  // At these exposures the ground spans 9 to 20 grey levels (60 well lit) and the rail
  // heads stand out from the ballast by a third to a twelfth of their lit contrast, while
  // the noise stays 2 grey levels: every edge is weaker, none is lost. At a twelfth the
  // error grows to about one sigma (10 mm), which sigma covers.
  for (const double exposure : {0.3, 0.15, 1.0 / 12.0}) {
    const synth::RailsRendering scene = render(exposure, 0.0, 80);
    const Measurement m = measure(scene.image);
    ASSERT_TRUE(m.ok) << "exposure " << exposure << ": flags " << flag_text(m.flags);
    if (exposure >= 0.15) {
      EXPECT_NEAR(m.distance_m, kDistance, 0.01) << "exposure " << exposure;
    }
    EXPECT_LT(std::abs(m.distance_m - kDistance), 3.0 * m.sigma_m) << "exposure " << exposure;
  }
}

TEST(LowContrast, TrackingHoldsThroughADipInExposure) {
  // A cab camera driving into shade: frames 3 to 5 at a sixth of the light, as an
  // auto-exposure that lags behind gives them.
  RailMeter meter(model::Normalization(640, 368), kAlpha);
  for (int frame = 0; frame < 8; ++frame) {
    const double exposure = frame >= 3 && frame <= 5 ? 1.0 / 6.0 : 1.0;
    const Measurement m = meter.measure(render(exposure, 0.5 * frame).image);
    ASSERT_TRUE(m.ok) << "frame " << frame << ": flags " << flag_text(m.flags);
    EXPECT_NEAR(m.distance_m, kDistance, 0.01) << "frame " << frame;
    if (frame > 0) {
      EXPECT_TRUE(m.tracked) << "frame " << frame;
    }
  }
}

TEST(LowContrast, ADarkFrameOfTexturedGroundButNoRailsGivesNoDistance) {
  // Noise over a dim frame (spanning 7 grey levels), the threshold at its floor: noise
  // makes no rails.
  cv::Mat ground(368, 640, CV_8U);
  cv::randu(ground, 0, 8);
  const Measurement m = measure(ground);
  EXPECT_FALSE(m.ok) << "d = " << m.distance_m;
  EXPECT_TRUE(m.flags & kFewerThanFourRails) << "flags " << flag_text(m.flags);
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
