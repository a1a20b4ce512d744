// RailMeter on rendered scenes of more than two tracks, with decoys beside them (a kerb, a
// platform edge, an embankment) and a curve: every pair of neighbouring tracks found is
// measured against the renderer's truth, and a decoy never gives a distance.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "divcam/rails/rail_meter.hpp"
#include "divcam/synth/rails_scene.hpp"

namespace divcam::rails {
namespace {

constexpr double kAlpha = -0.2;

struct Scene {
  synth::Camera camera;
  synth::RailsRendering rendering;
};

Scene render(const synth::RailsSpec& spec, int width = 1280, int height = 720, const synth::Effects& extra = {}) {
  Scene scene;
  scene.camera.width = width;
  scene.camera.height = height;
  scene.camera.lens = synth::DivisionLens{kAlpha};
  synth::Effects effects = extra;
  effects.noise_sigma = 2.0;
  effects.seed = 11;
  scene.rendering = synth::render_rails(scene.camera, spec, synth::RailsView::cab(), effects);
  return scene;
}

synth::RailsSpec tracks(std::vector<double> x, std::vector<synth::Decoy> decoys = {}) {
  synth::RailsSpec spec;
  spec.tracks = std::move(x);
  spec.decoys = std::move(decoys);
  return spec;
}

// The truth distance of neighbouring tracks nearest `measured`.
double nearest_truth(const synth::RailsSpec& spec, double measured) {
  const std::vector<double> x = spec.track_x();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k + 1 < x.size(); ++k)
    if (std::abs(x[k + 1] - x[k] - measured) < std::abs(best - measured)) best = x[k + 1] - x[k];
  return best;
}

TEST(MultiTrack, ThreeTracksMeasureTheCameraTrackAgainstEachNeighbour) {
  const synth::RailsSpec spec = tracks({-4.7, 0.0, 4.5});
  const Scene scene = render(spec);
  for (const auto& [choice, expected] :
       {std::pair{PairChoice::nearest, 4.5}, std::pair{PairChoice::left, 4.7}, std::pair{PairChoice::right, 4.5}}) {
    RailMeterOptions options;
    options.pair = choice;
    RailMeter meter(scene.camera.normalization(), kAlpha, options);
    const Measurement m = meter.measure(scene.rendering.image);
    ASSERT_TRUE(m.ok) << "flags " << m.flags;
    EXPECT_NEAR(m.distance_m, expected, 0.01);
    ASSERT_EQ(m.pairs.size(), 2u);
    EXPECT_EQ(m.reference_track, 1) << "the camera rides the middle track";
    EXPECT_NEAR(m.pairs[0].distance_m, 4.7, 0.01);
    EXPECT_NEAR(m.pairs[1].distance_m, 4.5, 0.01);
    EXPECT_EQ(m.pairs[static_cast<std::size_t>(m.measured_pair)].distance_m, m.distance_m);
  }
}

TEST(MultiTrack, FourTracksWithAPlatformAndAKerbGiveOnlyTrueDistances) {
  const synth::RailsSpec spec =
      tracks({-4.7, 0.0, 4.5, 9.2}, {synth::parse_decoy("platform:11"), synth::parse_decoy("kerb:-6.6")});
  const Scene scene = render(spec);
  RailMeter meter(scene.camera.normalization(), kAlpha);
  const Measurement m = meter.measure(scene.rendering.image);
  ASSERT_TRUE(m.ok) << "flags " << m.flags;
  EXPECT_NEAR(m.distance_m, 4.5, 0.01);
  EXPECT_GE(m.pairs.size(), 2u) << "both neighbours of the camera's track";
  for (const PairMeasurement& pair : m.pairs) {
    if (pair.ok) {
      EXPECT_NEAR(pair.distance_m, nearest_truth(spec, pair.distance_m), 0.01)
          << "tracks " << pair.left_track << "-" << pair.right_track;
    }
  }
}

// One track and lines beside it that are not rails: no pair of them is two tracks.
TEST(MultiTrack, DecoysBesideOneTrackGiveNoDistance) {
  for (const char* decoys : {"kerb:2.6,platform:-2.4", "embankment:2.2,kerb:-2.5", "platform:2.4,kerb:4.2"}) {
    std::vector<synth::Decoy> list;
    std::string text = decoys;
    for (std::size_t start = 0, comma; start < text.size(); start = comma + 1) {
      comma = text.find(',', start);
      if (comma == std::string::npos) comma = text.size();
      list.push_back(synth::parse_decoy(text.substr(start, comma - start)));
    }
    const Scene scene = render(tracks({0.0}, list));
    RailMeter meter(scene.camera.normalization(), kAlpha);
    const Measurement m = meter.measure(scene.rendering.image);
    EXPECT_FALSE(m.ok) << decoys << ": d = " << m.distance_m;
    for (const PairMeasurement& pair : m.pairs) EXPECT_FALSE(pair.ok) << decoys;
  }
}

TEST(MultiTrack, DecoysBesideTwoTracksLeaveTheirDistance) {
  for (const char* decoy : {"platform:6.5", "kerb:-2.5", "embankment:-2.2", "kerb:7.0"}) {
    const Scene scene = render(tracks({0.0, 4.5}, {synth::parse_decoy(decoy)}));
    RailMeter meter(scene.camera.normalization(), kAlpha);
    const Measurement m = meter.measure(scene.rendering.image);
    ASSERT_TRUE(m.ok) << decoy << ": flags " << m.flags;
    EXPECT_NEAR(m.distance_m, 4.5, 0.01) << decoy;
  }
}

// Rails are straight near the camera: the straight part beyond which the tracks bend away
// still measures.
TEST(MultiTrack, ACurveAheadLeavesTheStraightPartToMeasure) {
  synth::RailsSpec spec = tracks({0.0, 4.5});
  spec.curve_radius = 400.0;
  spec.curve_start = 30.0;
  const Scene scene = render(spec);
  RailMeter meter(scene.camera.normalization(), kAlpha);
  const Measurement m = meter.measure(scene.rendering.image);
  ASSERT_TRUE(m.ok) << "flags " << m.flags;
  EXPECT_NEAR(m.distance_m, 4.5, 0.01);
}

// What a real camera adds (a quarter of the pixels, blur, noise, JPEG): both pairs of the
// three tracks measure within a centimetre, and within three sigma. Far away the heads
// image a pixel or two wide and their ridge centers leave the center lines; measured on
// the whole arcs the pairs come out 1.5-2 cm short.
TEST(MultiTrack, ThreeTracksThroughAPoorCamera) {
  synth::Effects effects;
  effects.blur_sigma = 1.0;
  effects.noise_sigma = 2.0;
  effects.jpeg_quality = 80;
  const Scene scene = render(tracks({-4.5, 0.0, 4.5}), 640, 368, effects);
  RailMeter meter(scene.camera.normalization(), kAlpha);
  const Measurement m = meter.measure(scene.rendering.image);
  ASSERT_TRUE(m.ok) << "flags " << m.flags;
  EXPECT_NEAR(m.distance_m, 4.5, 0.01);
  ASSERT_EQ(m.pairs.size(), 2u);
  for (const PairMeasurement& pair : m.pairs) {
    ASSERT_TRUE(pair.ok) << "flags " << pair.flags;
    EXPECT_NEAR(pair.distance_m, 4.5, 0.01);
    EXPECT_LT(std::abs(pair.distance_m - 4.5), 3.0 * pair.sigma_m);
  }
}

}  // namespace
}  // namespace divcam::rails
