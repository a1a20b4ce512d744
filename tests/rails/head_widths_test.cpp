// Head widths: a neighbour's rail is compared with the camera's rails at the same rows
// (HeadWidths), and the meter refuses a neighbour whose "rail" images much wider than a
// rail head there (kWideRidge): rendered neighbours with heads of 2, 6 and 10 times the
// camera's width (the last two strips of 0.4-0.7 m, a platform's edge), on otherwise the
// same scene. The blur widens every head to about 3 px at 640x360, so twice the width
// images about 1.2 times as wide, six times about 3 times.
#include <gtest/gtest.h>

#include "divcam/rails/rail_meter.hpp"
#include "cab_scene.hpp"
#include "head_widths.hpp"

namespace divcam::rails {
namespace {

// A rail with points on rows [first, last) at column u, `width(row)` wide.
template <typename Width>
Rail rail_on_rows(int first, int last, double u, Width width) {
  Rail rail;
  for (int row = first; row < last; ++row) {
    rail.points_px.emplace_back(u, row);
    rail.widths_px.push_back(static_cast<float>(width(row)));
  }
  return rail;
}

// Rail heads image wider towards the bottom of the frame (nearer the camera); at the same
// rows the ratio is that of the widths, whatever the rows.
TEST(HeadWidths, TheRatioIsTakenAtTheSameRows) {
  const auto near_wider = [](int row) { return 1.0 + 0.02 * row; };
  HeadWidths widths;
  widths.set_reference(rail_on_rows(100, 300, 300.0, near_wider), rail_on_rows(100, 300, 340.0, near_wider));

  // The same heads farther up only: as wide as the camera's at those rows, though narrower
  // than the camera's rails over their whole length.
  const auto same = widths.ratio(rail_on_rows(100, 160, 100.0, near_wider));
  ASSERT_TRUE(same);
  EXPECT_NEAR(*same, 1.0, 1e-6);
  const auto wide = widths.ratio(rail_on_rows(150, 250, 100.0, [&](int row) { return 4.0 * near_wider(row); }));
  ASSERT_TRUE(wide);
  EXPECT_NEAR(*wide, 4.0, 1e-5);

  // No rows in common, or too few: no ratio.
  EXPECT_FALSE(widths.ratio(rail_on_rows(0, 90, 100.0, near_wider)));
  EXPECT_FALSE(widths.ratio(rail_on_rows(100, 100 + static_cast<int>(HeadWidths::kMinPoints) - 1, 100.0, near_wider)));
  EXPECT_FALSE(widths.ratio(Rail{}));
}

constexpr double kAlpha = -0.12;

// The neighbour's heads (at x = 3.75 and 5.25 m) rendered `scale` times as wide as the
// camera's, their center lines where they were.
cv::Mat with_neighbour_heads(const synth::Camera& cam, double scale, synth::RailsTruth& truth) {
  synth::RailsSpec spec;
  spec.tracks = {0.0, 4.5};
  synth::Effects effects;
  effects.noise_sigma = 2.0;
  effects.seed = 5;
  const synth::RailsRendering standard = synth::render_rails(cam, spec, synth::RailsView::cab(), effects);
  spec.head_width *= scale;
  const synth::RailsRendering wide = synth::render_rails(cam, spec, synth::RailsView::cab(), effects);
  truth = standard.truth;
  return join(standard.image, wide.image, standard.truth, 2.25);
}

TEST(HeadWidths, TheMeterRefusesANeighbourOfRidgesTooWideForRails) {
  const synth::Camera cam = cab_camera(640, 360, kAlpha);
  for (const double scale : {1.0, 2.0, 6.0, 10.0}) {
    synth::RailsTruth truth;
    const cv::Mat image = with_neighbour_heads(cam, scale, truth);
    RailMeter meter(cam.normalization(), kAlpha);
    const Measurement m = meter.measure(image);
    if (scale < RailMeterOptions{}.max_neighbour_width_ratio) {
      ASSERT_TRUE(m.ok) << "heads " << scale << " times as wide: flags " << flag_text(m.flags);
      EXPECT_NEAR(m.distance_m, 4.5, 0.02) << "scale " << scale;
    } else {
      EXPECT_FALSE(m.ok) << "heads " << scale << " times as wide: d = " << m.distance_m;
      EXPECT_TRUE(m.flags & kWideRidge) << "scale " << scale << ": flags " << flag_text(m.flags);
      // Told that wider heads are rails, it measures them.
      RailMeterOptions lenient;
      lenient.max_neighbour_width_ratio = 2.0 * scale;
      RailMeter told(cam.normalization(), kAlpha, lenient);
      const Measurement again = told.measure(image);
      ASSERT_TRUE(again.ok) << "flags " << flag_text(again.flags);
      EXPECT_NEAR(again.distance_m, 4.5, 0.1) << "a wide strip's center line is less sharp than a head's";
    }
  }
}

// Every pair in view is described, also one that does not hold the camera's track: a rail
// of either of its tracks must image about as wide as the camera's.
TEST(HeadWidths, APairBesideTheCamerasTrackIsCheckedOnBothItsTracks) {
  const synth::Camera cam = cab_camera(1280, 720, kAlpha);
  synth::RailsSpec spec;
  spec.tracks = {0.0, 4.0, 8.0};
  synth::Effects effects;
  effects.noise_sigma = 2.0;
  effects.seed = 5;
  const synth::RailsRendering standard = synth::render_rails(cam, spec, synth::RailsView::cab(), effects);
  spec.head_width *= 10.0;
  const synth::RailsRendering wide = synth::render_rails(cam, spec, synth::RailsView::cab(), effects);
  const Measurement all = RailMeter(cam.normalization(), kAlpha).measure(standard.image);
  ASSERT_EQ(all.pairs.size(), 2u) << "flags " << flag_text(all.flags);
  for (const PairMeasurement& pair : all.pairs) EXPECT_TRUE(pair.ok) << "flags " << flag_text(pair.flags);
  EXPECT_NEAR(all.pairs[0].distance_m, 4.0, 0.02);
  EXPECT_NEAR(all.pairs[1].distance_m, 4.0, 0.05) << "the far track's rails image short and thin";
  // The farthest track's heads (at 7.25 and 8.75 m) ten times as wide: the pair beside the
  // camera's gives no distance, the camera's own pair still does.
  const cv::Mat image = join(standard.image, wide.image, standard.truth, 6.0);
  const Measurement m = RailMeter(cam.normalization(), kAlpha).measure(image);
  ASSERT_EQ(m.pairs.size(), 2u) << "flags " << flag_text(m.flags);
  ASSERT_EQ(m.reference_track, 0);
  EXPECT_TRUE(m.ok && m.measured_pair == 0) << "flags " << flag_text(m.flags);
  EXPECT_NEAR(m.distance_m, 4.0, 0.02);
  EXPECT_FALSE(m.pairs[1].ok) << "d = " << m.pairs[1].distance_m;
  EXPECT_TRUE(m.pairs[1].flags & kWideRidge) << "flags " << flag_text(m.pairs[1].flags);
}

}  // namespace
}  // namespace divcam::rails
