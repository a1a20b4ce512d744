// The model's point maps (Eq. 3, Eq. 6) over a batch of a 1280x720 frame's pixels, the
// constrained arc fit of one rail edge and the rail distance with uncertainty (Eq. 28).
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "divcam/model/arc_fit.hpp"
#include "divcam/model/circle.hpp"
#include "divcam/model/division.hpp"
#include "divcam/model/normalization.hpp"
#include "divcam/model/rail_distance.hpp"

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

// `count` noisy (0.3 px at 1280x720) distorted points of the scene line l, a stretch of
// scene length 0.8 centered on its foot point.
std::vector<divcam::model::Vec2> arc_points(const divcam::model::Vec3& line, double alpha, int count,
                                            std::mt19937_64& rng) {
  using divcam::model::Vec2;
  const divcam::model::DivisionModel lens(alpha);
  std::normal_distribution<double> noise(0.0, 0.3 / 734.4);
  const Vec2 normal = line.head<2>().normalized();
  const Vec2 foot = -line.z() / line.head<2>().norm() * normal;
  std::vector<Vec2> points;
  for (int i = 0; i < count; ++i) {
    const Vec2 xi = foot + (-0.4 + 0.8 * i / (count - 1)) * Vec2(-normal.y(), normal.x());
    points.push_back(*lens.distort(xi) + Vec2(noise(rng), noise(rng)));
  }
  return points;
}

void BM_ModelArcFit(benchmark::State& state) {
  std::mt19937_64 rng(1);
  const auto points = arc_points({0.6, 0.8, -0.2}, -0.25, static_cast<int>(state.range(0)), rng);
  for (auto _ : state) {
    benchmark::DoNotOptimize(divcam::model::fit_arc(points, -0.25));
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_ModelArcFit)->Arg(100)->Arg(500)->Arg(2000)->Unit(benchmark::kMicrosecond);

void BM_ModelRailDistanceWithSigma(benchmark::State& state) {
  std::mt19937_64 rng(2);
  std::array<divcam::model::Vec3, 4> centers;
  std::array<divcam::model::Mat3, 4> covariances;
  for (int k = 0; k < 4; ++k) {
    const auto fit = divcam::model::fit_arc(arc_points({1.0, 0.02 * k, -0.1 * k - 0.05}, -0.25, 500, rng), -0.25);
    centers[k] = fit->center;
    covariances[k] = fit->center_covariance;
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(divcam::model::rail_distance(centers, covariances, 1.5));
  }
}
BENCHMARK(BM_ModelRailDistanceWithSigma);

}  // namespace
