// Sleepers (SleeperProbe and the meter's no_sleepers check) on rendered cab scenes: the
// strip between a track's rails repeats at the sleeper spacing, the same period on every
// track, and a neighbour whose strip does not repeat (a rail and a wall's foot, here a
// track rendered without sleepers) gives no distance while the camera's track shows them.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "divcam/rails/rail_meter.hpp"
#include "divcam/synth/rails_scene.hpp"
#include "cab_scene.hpp"
#include "sleepers.hpp"

namespace divcam::rails {
namespace {

using model::Vec2;
using model::Vec3;

constexpr double kAlpha = -0.2;

synth::Camera camera() { return cab_camera(1280, 720, kAlpha); }

synth::RailsSpec two_tracks() {
  synth::RailsSpec spec;
  spec.tracks = {0.0, 4.5};
  return spec;
}

synth::Effects mild() {
  synth::Effects effects;
  effects.noise_sigma = 2.0;
  effects.blur_sigma = 1.0;
  effects.seed = 5;
  return effects;
}

synth::RailsRendering render(const synth::RailsLook& look = {}, const synth::Effects& effects = mild()) {
  return synth::render_rails(camera(), two_tracks(), synth::RailsView::cab(), effects, {}, look);
}

synth::RailsLook without_sleepers() {
  synth::RailsLook plain;
  plain.sleeper = plain.ballast;
  return plain;
}

// The scene-plane line of a rail (Eq. 3 applied to its center line).
Vec3 line_of(const synth::RailTruth& rail) { return rail.center.scene_line; }

// A ground row at camera depth Z lies c h / (Z cos p) below the horizon on the scene plane
// (camera height h, pitch p), and a ground point y ahead has Z = y cos p + h sin p, so
// u = 1/s grows by cos^2 p / (c h) per metre along the track.
double true_period_u(const synth::RailsTruth& truth) {
  const double p = truth.view.pitch;
  return truth.spec.sleeper_spacing * std::cos(p) * std::cos(p) / (truth.camera.c * truth.view.height);
}

// Every track's strip repeats at the sleeper spacing (within 5 %), at least this strongly.
void expect_repeat_at_spacing(const synth::RailsRendering& scene, double least_correlation) {
  const synth::RailsTruth& truth = scene.truth;
  ASSERT_TRUE(truth.vanishing_point_px);
  const Vec3 vanishing = line_of(truth.tracks[0].rails[0]).cross(line_of(truth.tracks[0].rails[1]));
  SleeperProbe probe(truth.camera.normalization(), kAlpha);
  for (const synth::TrackTruth& track : truth.tracks) {
    ASSERT_TRUE(probe.measure(scene.image, line_of(track.rails[0]), line_of(track.rails[1]), vanishing, 0.0));
    const std::optional<double> period = probe.period_u();
    ASSERT_TRUE(period) << "track at x = " << track.x;
    EXPECT_NEAR(*period, true_period_u(truth), 0.05 * true_period_u(truth)) << "track at x = " << track.x;
    EXPECT_GE(probe.correlation_at(*period), least_correlation) << "track at x = " << track.x;
  }
}

TEST(Sleepers, EveryTrackRepeatsAtTheSleeperSpacing) { expect_repeat_at_spacing(render(), 0.5); }

TEST(Sleepers, AStripWithoutSleepersDoesNotRepeat) {
  const synth::RailsRendering scene = render(without_sleepers());
  const synth::RailsTruth& truth = scene.truth;
  const Vec3 vanishing = line_of(truth.tracks[0].rails[0]).cross(line_of(truth.tracks[0].rails[1]));
  SleeperProbe probe(truth.camera.normalization(), kAlpha);
  for (const synth::TrackTruth& track : truth.tracks) {
    ASSERT_TRUE(probe.measure(scene.image, line_of(track.rails[0]), line_of(track.rails[1]), vanishing, 0.0));
    const double at_spacing = probe.correlation_at(true_period_u(truth));
    EXPECT_LT(at_spacing, probe.options().min_correlation) << "track at x = " << track.x;
  }
}

TEST(Sleepers, ANeighbourWithoutSleepersGivesNoDistance) {
  const synth::RailsRendering sleepered = render();
  const synth::RailsRendering bare = render(without_sleepers());
  const double truth_d = sleepered.truth.pairs[0].distance;

  // Both tracks with sleepers, and both without: measured (nothing is asked of a
  // neighbour when the camera's own track shows none).
  for (const cv::Mat* image : {&sleepered.image, &bare.image}) {
    RailMeter meter(camera().normalization(), kAlpha);
    const Measurement m = meter.measure(*image);
    ASSERT_TRUE(m.ok) << flag_names(m.flags).size();
    EXPECT_NEAR(m.distance_m, truth_d, 0.01);
  }
  // The camera's track with sleepers, the neighbour (3.75 m to 5.25 m) without.
  const cv::Mat joined = join(sleepered.image, bare.image, sleepered.truth, 2.25);
  RailMeter meter(camera().normalization(), kAlpha);
  const Measurement m = meter.measure(joined);
  EXPECT_FALSE(m.ok) << "d = " << m.distance_m;
  EXPECT_TRUE(m.flags & kNoSleepers) << "flags " << m.flags;
}

// In a stream, a tracked pair that showed its sleepers keeps them over a gap of up to
// sleeper_gap_frames frames in a row (motion blur, compression); a longer gap flags the
// frame, and a full search never forgives a bare neighbour.
TEST(Sleepers, ATrackedPairBridgesAShortGapInItsSleepers) {
  const synth::RailsRendering sleepered = render();
  const synth::RailsRendering bare = render(without_sleepers());
  const cv::Mat joined = join(sleepered.image, bare.image, sleepered.truth, 2.25);
  RailMeterOptions options;
  options.sleeper_gap_frames = 2;
  RailMeter meter(camera().normalization(), kAlpha, options);
  for (int round = 0; round < 2; ++round) {
    ASSERT_TRUE(meter.measure(sleepered.image).ok) << "round " << round;
    for (std::size_t gap = 1; gap <= options.sleeper_gap_frames; ++gap) {
      const Measurement m = meter.measure(joined);
      EXPECT_TRUE(m.ok && m.tracked) << "round " << round << ", frame " << gap << " of the gap: flags " << m.flags;
    }
    const Measurement after = meter.measure(joined);
    EXPECT_FALSE(after.ok) << "round " << round << ": a gap longer than sleeper_gap_frames";
    EXPECT_TRUE(after.flags & kNoSleepers) << "round " << round << ": flags " << after.flags;
  }
}

// What real cameras add: the repeat keeps its period on both tracks, strong enough for the
// meter's check, and the check still tells a neighbour without sleepers.
struct Impairment {
  const char* name;
  synth::Effects effects;
};

class SleepersUnder : public ::testing::TestWithParam<Impairment> {};

TEST_P(SleepersUnder, TheRepeatKeepsItsPeriodAndTellsABareNeighbour) {
  const synth::Effects& effects = GetParam().effects;
  const synth::RailsRendering sleepered = render({}, effects);
  const synth::RailsTruth& truth = sleepered.truth;
  expect_repeat_at_spacing(sleepered, SleeperOptions{}.min_correlation);
  RailMeter both(camera().normalization(), kAlpha);
  const Measurement measured = both.measure(sleepered.image);
  ASSERT_TRUE(measured.ok) << "flags " << measured.flags;
  EXPECT_NEAR(measured.distance_m, truth.pairs[0].distance, 0.01);

  const synth::RailsRendering bare = render(without_sleepers(), effects);
  RailMeter one(camera().normalization(), kAlpha);
  const Measurement m = one.measure(join(sleepered.image, bare.image, truth, 2.25));
  EXPECT_FALSE(m.ok) << "d = " << m.distance_m;
  EXPECT_TRUE(m.flags & kNoSleepers) << "flags " << m.flags;
}

synth::Effects with(void (*change)(synth::Effects&)) {
  synth::Effects effects = mild();
  change(effects);
  return effects;
}

INSTANTIATE_TEST_SUITE_P(
    RealCameras, SleepersUnder,
    ::testing::Values(Impairment{"blur_2px", with([](synth::Effects& e) { e.blur_sigma = 2.0; })},
                      Impairment{"jpeg_q50", with([](synth::Effects& e) { e.jpeg_quality = 50; })},
                      // Darker towards the horizon by a factor of 4: the strip's trend.
                      Impairment{"uneven_light", with([](synth::Effects& e) {
                                   e.light_ramp = 4.0;
                                   e.light_ramp_angle = M_PI / 2;
                                 })},
                      Impairment{"noise_6", with([](synth::Effects& e) { e.noise_sigma = 6.0; })}),
    [](const ::testing::TestParamInfo<Impairment>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace divcam::rails
