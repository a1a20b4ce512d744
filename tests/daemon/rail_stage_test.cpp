// The rails stage: in line (lossless) it measures every offered frame exactly as the rail
// meter does; beside the stream it measures frames it was offered, never blocks on them and
// reports a failure of its thread; the rate limit and a new lens take effect.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "divcam/core/error.hpp"
#include "divcam/daemon/rail_stage.hpp"
#include "divcam/synth/rails_scene.hpp"

namespace divcam::daemon {
namespace {

using namespace std::chrono_literals;

constexpr double kAlpha = -0.2;
constexpr std::int64_t kFrameNs = 1'000'000'000 / 60;

struct Scene {
  synth::Camera camera;
  std::vector<cv::Mat> frames;  // a short drive along the tracks
  Scene() {
    camera.width = 640;
    camera.height = 360;
    camera.lens = synth::DivisionLens{kAlpha};
    for (int k = 0; k < 3; ++k) {
      synth::RailsView view = synth::RailsView::cab();
      view.along += 0.13 * k;
      frames.push_back(synth::render_rails(camera, {}, view, {}).image);
    }
  }
};

const Scene& scene() {
  static const Scene s;
  return s;
}

RailLens lens(std::uint64_t generation = 1, double alpha = kAlpha) { return {generation, alpha, model::Vec2::Zero()}; }

TEST(RailStage, InLineItMeasuresEveryFrameAsTheRailMeterDoes) {
  const Scene& s = scene();
  Metrics metrics;
  RailStage stage(s.camera.width, s.camera.height, {}, /*synchronous=*/true, metrics);
  EXPECT_EQ(stage.latest().count, 0u);
  rails::RailMeter reference(s.camera.normalization(), kAlpha);
  for (std::uint64_t i = 0; i < 6; ++i) {
    const cv::Mat& frame = s.frames[i % s.frames.size()];
    ASSERT_TRUE(stage.wants(static_cast<std::int64_t>(i) * kFrameNs));
    stage.offer(frame, 100 + i, static_cast<std::int64_t>(i) * kFrameNs, lens());
    const RailReading r = stage.latest();
    const rails::Measurement expected = reference.measure(frame);
    EXPECT_EQ(r.count, i + 1);
    EXPECT_EQ(r.source_sequence, 100 + i);
    ASSERT_TRUE(expected.ok);
    EXPECT_EQ(r.summary.ok, expected.ok);
    EXPECT_EQ(r.shm.flags, DIVCAM_SHM_MEAS_DISTANCE_VALID);
    EXPECT_DOUBLE_EQ(r.shm.distance_m, expected.distance_m);
    EXPECT_DOUBLE_EQ(r.shm.sigma_m, expected.sigma_m);
    EXPECT_EQ(r.shm.rails_valid, 4u);
    for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(r.shm.rails[3][k], expected.rails[3].center[k]);
    EXPECT_NEAR(r.summary.distance_m, 4.5, 0.03);  // the scene's track distance
  }
  EXPECT_EQ(metrics.rail_measurements, 6u);
  EXPECT_EQ(metrics.measurements_ok, 6u);
}

TEST(RailStage, TheRateLimitFollowsTheFrameTimestamps) {
  const Scene& s = scene();
  Metrics metrics;
  RailsConfig config;
  config.max_rate_hz = 10.0;  // every 6th frame of a 60 fps stream
  RailStage stage(s.camera.width, s.camera.height, config, true, metrics);
  for (std::int64_t i = 0; i < 30; ++i)
    stage.offer(s.frames[0], static_cast<std::uint64_t>(i), i * kFrameNs, lens());
  EXPECT_EQ(stage.latest().count, 5u);
  EXPECT_EQ(stage.latest().source_sequence, 24u);
  // A replay that starts over: its timestamps run back, and the next frame is measured.
  stage.offer(s.frames[0], 30, 0, lens());
  EXPECT_EQ(stage.latest().count, 6u);
}

TEST(RailStage, BesideTheStreamItMeasuresOfferedFramesAndSkipsTheRest) {
  const Scene& s = scene();
  Metrics metrics;
  RailStage stage(s.camera.width, s.camera.height, {}, /*synchronous=*/false, metrics);
  // Offered far faster than it measures: most frames are skipped, none waits.
  std::uint64_t offered = 0;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (stage.latest().count < 5 && std::chrono::steady_clock::now() < deadline) {
    const std::int64_t t = static_cast<std::int64_t>(offered) * kFrameNs;
    if (stage.wants(t)) stage.offer(s.frames[offered % s.frames.size()], offered, t, lens());
    ++offered;
    std::this_thread::sleep_for(100us);
  }
  const RailReading r = stage.latest();
  ASSERT_GE(r.count, 5u);
  EXPECT_LT(r.count, offered);
  EXPECT_LT(r.source_sequence, offered);
  EXPECT_TRUE(r.summary.ok);
  EXPECT_NEAR(r.summary.distance_m, 4.5, 0.03);
  EXPECT_EQ(metrics.rail_measurements.load(), r.count);
}

TEST(RailStage, ANewLensGetsANewMeter) {
  // The same frames through a lens of the wrong alpha give another distance; going back
  // to the first lens (a new generation) measures as before.
  const Scene& s = scene();
  Metrics metrics;
  RailStage stage(s.camera.width, s.camera.height, {}, true, metrics);
  stage.offer(s.frames[0], 1, 0, lens(1));
  const double right = stage.latest().shm.distance_m;
  stage.offer(s.frames[0], 2, kFrameNs, lens(2, 0.0));
  const RailReading wrong = stage.latest();
  stage.offer(s.frames[0], 3, 2 * kFrameNs, lens(3));
  EXPECT_NEAR(right, 4.5, 0.03);
  EXPECT_GT(std::abs(wrong.summary.distance_m - right), 0.01) << "alpha 0 measured like alpha " << kAlpha;
  EXPECT_DOUBLE_EQ(stage.latest().shm.distance_m, right);
}

TEST(RailStage, AFailureOfItsThreadIsReportedNotLost) {
  // An alpha that puts the image corners on the circle C_alpha cannot make a meter.
  const Scene& s = scene();
  Metrics metrics;
  RailStage inline_stage(s.camera.width, s.camera.height, {}, true, metrics);
  EXPECT_THROW(inline_stage.offer(s.frames[0], 1, 0, lens(1, -1.5)), Error);

  RailStage stage(s.camera.width, s.camera.height, {}, false, metrics);
  stage.offer(s.frames[0], 1, 0, lens(1, -1.5));
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  std::string error;
  while (error.empty() && std::chrono::steady_clock::now() < deadline) {
    try {
      stage.latest();
      std::this_thread::sleep_for(1ms);
    } catch (const Error& e) {
      error = e.what();
    }
  }
  EXPECT_NE(error.find("rail measurement: "), std::string::npos) << error;
}

}  // namespace
}  // namespace divcam::daemon
