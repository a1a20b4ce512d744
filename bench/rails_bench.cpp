// RailMeter per 1280x720 frame: the full search, and a tracked frame (the stream case the
// daemon runs at 30 fps, budget 20 ms on one thread), looking for bright rail heads only
// and for both kinds (the default), in one run so that their ratio is the dark heads' cost.
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>

#include "divcam/rails/rail_meter.hpp"
#include "divcam/synth/rails_scene.hpp"

namespace {

constexpr double kAlpha = -0.2;

const cv::Mat& rails_frame() {
  static const cv::Mat frame = [] {
    divcam::synth::Camera camera;
    camera.lens = divcam::synth::DivisionLens{kAlpha};
    divcam::synth::Effects effects;
    effects.noise_sigma = 2.0;
    return divcam::synth::render_rails(camera, {}, divcam::synth::RailsView::cab(), effects).image;
  }();
  return frame;
}

void BM_RailsFullSearch(benchmark::State& state, divcam::rails::Polarity polarity) {
  cv::setNumThreads(1);
  const cv::Mat& frame = rails_frame();
  divcam::rails::RailMeterOptions options;
  options.track = false;
  options.ridges.polarity = polarity;
  divcam::rails::RailMeter meter(divcam::model::Normalization(frame.cols, frame.rows), kAlpha, options);
  for (auto _ : state) benchmark::DoNotOptimize(meter.measure(frame));
}
BENCHMARK_CAPTURE(BM_RailsFullSearch, bright, divcam::rails::Polarity::bright)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RailsFullSearch, either, divcam::rails::Polarity::either)->Unit(benchmark::kMillisecond);

void BM_RailsTracked(benchmark::State& state, divcam::rails::Polarity polarity) {
  cv::setNumThreads(1);
  const cv::Mat& frame = rails_frame();
  divcam::rails::RailMeterOptions options;
  options.ridges.polarity = polarity;
  divcam::rails::RailMeter meter(divcam::model::Normalization(frame.cols, frame.rows), kAlpha, options);
  if (!meter.measure(frame).ok) {
    state.SkipWithError("no measurement on the rendered frame");
    return;
  }
  divcam::rails::Measurement m;  // reused, as the daemon does: no allocation per frame
  for (auto _ : state) {
    meter.measure(frame, m);
    if (!m.tracked) state.SkipWithError("lost the rails");
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK_CAPTURE(BM_RailsTracked, bright, divcam::rails::Polarity::bright)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RailsTracked, either, divcam::rails::Polarity::either)->Unit(benchmark::kMillisecond);

}  // namespace
