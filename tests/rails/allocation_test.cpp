// RailMeter::measure(frame, out) in the steady state of a stream allocates nothing: every
// heap allocation of the process is counted (support/allocation_counter.hpp).
#include <gtest/gtest.h>

#include <array>
#include <cstdlib>
#include <vector>

#include "divcam/rails/rail_meter.hpp"
#include "divcam/synth/rails_scene.hpp"
#include "support/allocation_counter.hpp"

namespace divcam::rails {
namespace {

using test_support::allocations;
using test_support::kCountsMalloc;
using test_support::start_counting;
using test_support::stop_counting;

// A short drive along the tracks of `spec`: the sleepers and the ballast move under the
// rails, and every frame has its own noise.
std::vector<cv::Mat> drive(const synth::Camera& camera, const synth::RailsSpec& spec) {
  std::vector<cv::Mat> frames;
  for (int k = 0; k < 4; ++k) {
    synth::RailsView view = synth::RailsView::cab();
    view.along += 0.13 * k;
    synth::Effects effects;
    effects.noise_sigma = 2.0;
    effects.seed = 40 + static_cast<std::uint64_t>(k);
    frames.push_back(synth::render_rails(camera, spec, view, effects).image);
  }
  return frames;
}

// Tracked frames of the drive, once every buffer has its size, allocate nothing and each
// measure 4.5 m; `curve_ahead`: on the rails' straight parts, or on their whole arcs.
void expect_tracked_frames_allocate_nothing(const std::vector<cv::Mat>& frames, const synth::Camera& camera,
                                            bool curve_ahead) {
  RailMeter meter(camera.normalization(), -0.2);
  Measurement m;
  // Warm-up: the full search, then tracked frames until every buffer has its size.
  for (int pass = 0; pass < 2; ++pass)
    for (const cv::Mat& frame : frames) {
      meter.measure(frame, m);
      ASSERT_TRUE(m.ok) << "flags " << m.flags;
    }
  ASSERT_TRUE(m.tracked);

  constexpr int kFrames = 12;
  int tracked = 0, ok = 0, ahead = 0;
  std::array<double, kFrames> distances{};
  start_counting();
  for (int i = 0; i < kFrames; ++i) {
    meter.measure(frames[static_cast<std::size_t>(i) % frames.size()], m);
    tracked += m.tracked;
    ok += m.ok;
    ahead += m.curve_ahead;
    distances[static_cast<std::size_t>(i)] = m.distance_m;
  }
  stop_counting();
  EXPECT_EQ(tracked, kFrames);
  EXPECT_EQ(ok, kFrames);
  EXPECT_EQ(ahead, curve_ahead ? kFrames : 0);
  EXPECT_EQ(allocations(), 0u) << (kCountsMalloc ? "malloc-family" : "operator new") << " calls over " << kFrames
                               << " tracked frames";
  for (const double d : distances) EXPECT_NEAR(d, 4.5, 0.01) << "the reused buffers hold the right rails";
}

synth::Camera camera() {
  synth::Camera camera;
  camera.lens = synth::DivisionLens{-0.2};
  return camera;
}

TEST(RailMeterAllocation, TrackedFramesOfAStreamAllocateNothing) {
  expect_tracked_frames_allocate_nothing(drive(camera(), {}), camera(), false);
}

// Into a curve 12 m ahead: the straight parts' fits and the whole arcs kept for the bands
// take turns in the same buffers.
TEST(RailMeterAllocation, TrackedFramesIntoACurveAllocateNothing) {
  synth::RailsSpec spec;
  spec.curve_radius = -300.0;
  spec.curve_start = 12.0;
  expect_tracked_frames_allocate_nothing(drive(camera(), spec), camera(), true);
}

// The counter sees what it should: a sanity check of the replaced allocators.
TEST(RailMeterAllocation, TheCounterSeesAllocations) {
  static std::vector<int>* volatile vector;  // volatile: the allocations cannot be elided
  static void* volatile block;
  start_counting();
  vector = new std::vector<int>(100);
  block = std::malloc(64);
  cv::Mat mat(64, 64, CV_8UC1);
  stop_counting();
  delete vector;
  std::free(block);
  if (kCountsMalloc)
    EXPECT_GE(allocations(), 4u) << "vector, its data, malloc and cv::Mat";
  else
    EXPECT_GE(allocations(), 2u) << "vector and its data (operator new)";
}

}  // namespace
}  // namespace divcam::rails
