// The synthetic camera's frame time: 1280x720 boards and rails at 4x4 supersampling
// (adaptive and full), and the live source's default 640x360 at 2x2.
#include <benchmark/benchmark.h>

#include "divcam/synth/sequence.hpp"

namespace {

using divcam::synth::SceneKind;
using divcam::synth::SynthSettings;

SynthSettings settings(SceneKind scene, int width, int height, int supersampling, bool adaptive) {
  SynthSettings s;
  s.scene = scene;
  s.camera.width = width;
  s.camera.height = height;
  s.camera.lens = divcam::synth::DivisionLens{-0.25};
  s.render.supersampling = supersampling;
  s.render.adaptive = adaptive;
  return s;
}

void BM_SynthFrame(benchmark::State& state, SynthSettings s) {
  for (auto _ : state) benchmark::DoNotOptimize(divcam::synth::render_frame(s).image.data);
  state.SetItemsProcessed(state.iterations() * s.camera.width * s.camera.height);
}

BENCHMARK_CAPTURE(BM_SynthFrame, board_720p_4x4_adaptive, settings(SceneKind::board, 1280, 720, 4, true))
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SynthFrame, board_720p_4x4_full, settings(SceneKind::board, 1280, 720, 4, false))
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SynthFrame, board_720p_16x16_adaptive, settings(SceneKind::board, 1280, 720, 16, true))
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SynthFrame, rails_720p_4x4, settings(SceneKind::rails, 1280, 720, 4, true))
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SynthFrame, rails_360p_2x2, settings(SceneKind::rails, 640, 360, 2, true))
    ->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
