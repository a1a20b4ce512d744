// The model's point maps (Eq. 3, Eq. 6) over a batch of a 1280x720 frame's pixels.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "divcam/model/division.hpp"
#include "divcam/model/normalization.hpp"

namespace {

std::vector<divcam::model::Vec2> frame_points(int width, int height) {
  const divcam::model::Normalization norm(width, height);
  std::vector<divcam::model::Vec2> points;
  points.reserve(static_cast<std::size_t>(width) * height);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) points.push_back(norm.to_normalized({u, v}));
  return points;
}

void BM_ModelUndistortBatch(benchmark::State& state) {
  const auto x = frame_points(1280, 720);
  std::vector<divcam::model::Vec2> xi(x.size());
  std::vector<std::uint8_t> valid(x.size());
  const divcam::model::DivisionModel lens(-0.25);
  for (auto _ : state) {
    benchmark::DoNotOptimize(lens.undistort(x, xi, valid));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(x.size()));
}
BENCHMARK(BM_ModelUndistortBatch)->Unit(benchmark::kMillisecond);

void BM_ModelDistortBatch(benchmark::State& state) {
  const auto xi = frame_points(1280, 720);
  std::vector<divcam::model::Vec2> x(xi.size());
  std::vector<std::uint8_t> valid(xi.size());
  const divcam::model::DivisionModel lens(-0.25);
  for (auto _ : state) {
    benchmark::DoNotOptimize(lens.distort(xi, x, valid));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(xi.size()));
}
BENCHMARK(BM_ModelDistortBatch)->Unit(benchmark::kMillisecond);

}  // namespace
