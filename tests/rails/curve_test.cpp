// Curves: a frame without four rails says `curved` (kCurved) when its rails bend away
// beyond their straight near part, on rendered single tracks through what a real camera
// adds (blur, noise, JPEG), and only then: a straight track, a platform's edge or a kerb
// beside it, and a curve whose straight part still measures, do not.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>

#include "divcam/rails/rail_meter.hpp"
#include "divcam/synth/rails_scene.hpp"
#include "bends.hpp"
#include "cab_scene.hpp"

namespace divcam::rails {
namespace {

constexpr double kAlpha = -0.2;

synth::Camera camera(int width, int height) { return cab_camera(width, height, kAlpha); }

// Rendered with what a poor real camera adds: 1.5 px blur, noise 4, JPEG 75; the camera
// `lateral` metres off the track's center.
cv::Mat render(const synth::RailsSpec& spec, const synth::Camera& cam, double lateral = 0.0) {
  synth::Effects effects;
  effects.blur_sigma = 1.5;
  effects.noise_sigma = 4.0;
  effects.jpeg_quality = 75;
  effects.seed = 5;
  synth::RailsView view = synth::RailsView::cab();
  view.lateral = lateral;
  return synth::render_rails(cam, spec, view, effects).image;
}

Measurement measure(const synth::RailsSpec& spec, const synth::Camera& cam, double lateral = 0.0) {
  RailMeter meter(cam.normalization(), kAlpha);
  return meter.measure(render(spec, cam, lateral));
}

synth::RailsSpec single_track(double curve_radius = 0.0, double curve_start = 40.0) {
  synth::RailsSpec spec;
  spec.tracks = {0.0};
  spec.curve_radius = curve_radius;
  spec.curve_start = curve_start;
  return spec;
}

// The side a bend turns to in the image, seen along the rail away from the camera: +1 right.
int turn(const Bend& bend) {
  const model::Vec2* nearest = &bend.rail.points_px.front();
  for (const model::Vec2& p : bend.rail.points_px)
    if (p.y() > nearest->y()) nearest = &p;
  const cv::Point2d away = bend.from_px - cv::Point2d(nearest->x(), nearest->y());
  const cv::Point2d right(-away.y, away.x);  // rows grow downwards
  return (bend.to_px - bend.from_px).dot(right) > 0.0 ? 1 : -1;
}

TEST(Curves, ASingleTrackThatCurvesAheadSaysCurved) {
  const synth::Camera cam = camera(1280, 720);
  // Radii from a sharp curve to a gentle one, either way, starting 12 or 20 m ahead.
  for (const auto& [radius, start] : {std::pair{250.0, 12.0}, std::pair{-250.0, 20.0}, std::pair{-400.0, 12.0},
                                      std::pair{1000.0, 20.0}}) {
    const std::string what = "R " + std::to_string(radius) + " m from " + std::to_string(start) + " m";
    const Measurement m = measure(single_track(radius, start), cam);
    EXPECT_FALSE(m.ok) << what;
    EXPECT_TRUE(m.flags & kFewerThanFourRails) << what << ": flags " << flag_text(m.flags);
    EXPECT_TRUE(m.flags & kCurved) << what << ": flags " << flag_text(m.flags);
    ASSERT_FALSE(m.bends.empty()) << what;
    for (const Bend& bend : m.bends) {
      // The renderer's curve bends right for a positive radius.
      EXPECT_EQ(turn(bend), radius > 0.0 ? 1 : -1) << what;
      // Beyond the straight part: farther up the frame, towards the horizon.
      EXPECT_LT(bend.to_px.y, bend.from_px.y) << what;
    }
  }
}

// Seen from 3 m beside the track, its rails enter the frame off the bottom middle: both
// rails bending the same way make the curve (here the track curves away from the camera's
// side; curving towards it, one rail's head is followed only 37 px to 5 px off its line,
// and the frame gives no reason).
TEST(Curves, BothRailsOfATrackBesideTheCameraBendTheSameWay) {
  const synth::Camera cam = camera(1280, 720);
  for (const auto& [radius, lateral] : {std::pair{250.0, -3.0}, std::pair{-250.0, 3.0}}) {
    const Measurement m = measure(single_track(radius, 12.0), cam, lateral);
    EXPECT_TRUE(m.flags & kCurved) << "R " << radius << " lateral " << lateral << ": flags " << flag_text(m.flags);
    int same_side = 0;
    for (const Bend& bend : m.bends) {
      EXPECT_FALSE(enters_bottom_middle(bend.rail, cam.normalization())) << "R " << radius;
      if (turn(bend) == (radius > 0.0 ? 1 : -1)) ++same_side;
    }
    EXPECT_GE(same_side, 2) << "R " << radius;
  }
}

// Every decoy at 1280x720; at 640x368, where the far rails are a pixel or two wide, the
// bare track and the decoy nearest it.
TEST(Curves, AStraightTrackAndLinesBesideItAreNotCurved) {
  const synth::Camera large = camera(1280, 720), small = camera(640, 368);
  for (const auto& [cam, decoy] : {std::pair{&large, ""}, std::pair{&large, "platform:2.2"}, std::pair{&large, "kerb:-2.4"},
                                   std::pair{&large, "embankment:2.0"}, std::pair{&small, ""},
                                   std::pair{&small, "embankment:2.0"}}) {
    const std::string what = std::to_string(cam->width) + " px, decoy '" + decoy + "'";
    synth::RailsSpec spec = single_track();
    if (*decoy) spec.decoys = {synth::parse_decoy(decoy)};
    const Measurement m = measure(spec, *cam);
    EXPECT_FALSE(m.ok) << what;
    EXPECT_TRUE(m.flags & kFewerThanFourRails) << what << ": flags " << flag_text(m.flags);
    EXPECT_FALSE(m.flags & kCurved) << what;
    EXPECT_TRUE(m.bends.empty()) << what;
  }
}

// Two tracks whose straight parts still measure: a distance, and no flag. Measured into
// the Measurement of a curved frame, whose bends go.
TEST(Curves, AMeasuredCurveCarriesNoBends) {
  // A curve to the left; MultiTrack.ACurveAheadLeavesTheStraightPartToMeasure measures one
  // to the right (R 400 m from 30 m, noise only, on a fresh meter).
  const synth::Camera cam = camera(1280, 720);
  const double radius = -300.0;
  RailMeter meter(cam.normalization(), kAlpha);
  Measurement m;
  meter.measure(render(single_track(radius, 12.0), cam), m);
  ASSERT_TRUE(m.flags & kCurved) << "flags " << flag_text(m.flags);
  ASSERT_FALSE(m.bends.empty());
  synth::RailsSpec spec = single_track(radius, 15.0);
  spec.tracks = {0.0, 4.5};
  meter.measure(render(spec, cam), m);
  ASSERT_TRUE(m.ok) << "flags " << flag_text(m.flags);
  EXPECT_NEAR(m.distance_m, 4.5, 0.03);
  EXPECT_TRUE(m.bends.empty());
}

// A stream into a curve of radius `radius` (< 0: to the left), through what a poor camera
// adds: once the camera's own rails bend ahead, the four rails are measured on their
// straight near parts, to within a centimetre with a sigma below 1.25 cm (near 1 cm when
// the bend starts 12 m ahead and leaves a short straight part); a whole arc would settle
// between the straight part and the bend, its residuals running together (a sigma of
// 1.5-2.5 cm). The full search does the same.
void expect_straight_parts_measured_into_a_curve(double radius) {
  const synth::Camera cam = camera(1280, 720);
  synth::RailsSpec spec = single_track(radius);
  spec.tracks = {0.0, 4.5};
  RailMeter meter(cam.normalization(), kAlpha);
  Measurement m;
  cv::Mat frame;
  for (const double start : {200.0, 40.0, 25.0, 15.0, 12.0}) {
    spec.curve_start = start;
    frame = render(spec, cam);
    meter.measure(frame, m);
    const std::string what = "R " + std::to_string(radius) + ", curve from " + std::to_string(start) + " m";
    ASSERT_TRUE(m.ok) << what << ": flags " << flag_text(m.flags);
    EXPECT_EQ(m.tracked, start < 200.0) << what;
    EXPECT_NEAR(m.distance_m, 4.5, 0.01) << what;
    EXPECT_LT(std::abs(m.distance_m - 4.5), 3.0 * m.sigma_m + 0.002) << what;
    if (start >= 25.0) {
      EXPECT_FALSE(m.curve_ahead) << what;
    }
    if (start > 15.0) continue;  // where the bend first shows depends on the noise
    EXPECT_TRUE(m.curve_ahead) << what;
    EXPECT_LT(m.sigma_m, 0.0125) << what;
  }
  RailMeter fresh(cam.normalization(), kAlpha);
  const Measurement searched = fresh.measure(frame);
  ASSERT_TRUE(searched.ok) << "R " << radius << ": flags " << flag_text(searched.flags);
  EXPECT_FALSE(searched.tracked);
  EXPECT_TRUE(searched.curve_ahead);
  EXPECT_NEAR(searched.distance_m, 4.5, 0.01);
}

// The neighbour on the outside of the curve.
TEST(Curves, TrackedIntoALeftCurveTheRailsMeasureTheirStraightParts) {
  expect_straight_parts_measured_into_a_curve(-300.0);
}

// The neighbour on the inside of the curve.
TEST(Curves, TrackedIntoARightCurveTheRailsMeasureTheirStraightParts) {
  expect_straight_parts_measured_into_a_curve(300.0);
}

}  // namespace
}  // namespace divcam::rails
