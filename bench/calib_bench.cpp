// Calibration of one 1080p frame of a Kalibr board (the target: at most 1 s per frame):
// tag detection (twice: original and undistorted view), edge sampling of all board lines
// and the joint fit. The frame is rendered once by the synthetic camera.
#include <benchmark/benchmark.h>

#include "divcam/board/board.hpp"
#include "divcam/calib/board_calibrator.hpp"
#include "divcam/calib/tag_detector.hpp"
#include "divcam/synth/board_scene.hpp"

namespace {

using namespace divcam;

struct Frame1080 {
  board::BoardSpec spec = board::parse_board_spec("kalibr:6x6:0.088:0.3");
  cv::Mat image;

  Frame1080() {
    synth::Camera camera;
    camera.width = 1920;
    camera.height = 1080;
    camera.lens = synth::DivisionLens{-0.3};
    const board::Board board(spec);
    synth::Effects effects;
    effects.noise_sigma = 2.0;
    image = synth::render_board(camera, board, synth::frame_board(camera, board, 0.8, 0.3, 0.2, 0.1), effects).image;
  }
};

const Frame1080& frame() {
  static const Frame1080 f;
  return f;
}

void BM_CalibrateFrame1080(benchmark::State& state) {
  const Frame1080& f = frame();
  for (auto _ : state) {
    calib::BoardCalibrator calibrator(f.spec);
    calibrator.add_frame(f.image);
    benchmark::DoNotOptimize(calibrator.solve());
  }
}
BENCHMARK(BM_CalibrateFrame1080)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DetectTags1080(benchmark::State& state) {
  const Frame1080& f = frame();
  const calib::TagDetector detector(f.spec);
  for (auto _ : state) benchmark::DoNotOptimize(detector.detect(f.image));
}
BENCHMARK(BM_DetectTags1080)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
