// The undistortion remap: divcam's LUT kernels against cv::remap with
// fixed-point (CV_16SC2 + CV_16UC1) and float maps of the same lens, and memcpy of the
// same frame (the floor), on the same random frame in the same run. Names:
//   Remap/<impl>/<format>/<W>x<H>/threads:<n>   (scripts/bench-ratios reads them)
//   RemapLut/<build>/<W>x<H>                    (LUT build time)
// The counter lut_bytes_per_px is the map memory per output pixel (RemapLut rows also give
// the whole map's, lut_mib). threads:1 cases report
// the thread's CPU time, the others wall time (UseRealTime).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstring>
#include <functional>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "divcam/image/frame.hpp"
#include "divcam/model/division.hpp"
#include "divcam/model/normalization.hpp"
#include "divcam/remap/remap.hpp"

namespace {

using divcam::image::PixelFormat;
namespace remap = divcam::remap;

constexpr double kAlpha = -0.25;

struct Format {
  const char* name;
  PixelFormat source;
  PixelFormat output;
  int source_type;  // cv::Mat type of the source as OpenCV sees it
};

// YUYV: OpenCV has no YUYV remap; cv_* remap the frame as a 2-channel image, which costs
// what a correct one would (its chroma is wrong). YUYV_GREY8 and YUYV_BGR24: cv_* run
// cv::cvtColor, then cv::remap.
const Format kFormats[] = {
    {"GREY8", PixelFormat::GREY, PixelFormat::GREY, CV_8UC1},
    {"BGR24", PixelFormat::BGR24, PixelFormat::BGR24, CV_8UC3},
    {"YUYV", PixelFormat::YUYV, PixelFormat::YUYV, CV_8UC2},
    {"YUYV_GREY8", PixelFormat::YUYV, PixelFormat::GREY, CV_8UC2},
    {"YUYV_BGR24", PixelFormat::YUYV, PixelFormat::BGR24, CV_8UC2},
};

// The frame of a case and the buffer its output goes to, one of each per shape and shared
// by every impl: the same frame in the same memory, so that no impl gains or loses by
// where its buffers happen to lie (their times moved by up to a third between runs when
// each case had buffers of its own).
cv::Mat& shared_mat(int width, int height, int type, bool random) {
  static std::map<std::tuple<int, int, int, bool>, cv::Mat> mats;
  cv::Mat& m = mats[{width, height, type, random}];
  if (m.empty()) {
    m.create(height, width, type);
    if (random) {
      cv::RNG rng(0x5eed);
      rng.fill(m, cv::RNG::UNIFORM, 0, 256);
    } else {
      m.setTo(0);
    }
  }
  return m;
}

int output_type(PixelFormat output) {
  switch (output) {
    case PixelFormat::GREY: return CV_8UC1;
    case PixelFormat::BGR24: return CV_8UC3;
    default: return CV_8UC2;  // YUYV
  }
}

// cv::remap's maps of the division model's inverse (Eq. 1, Eq. 6) for policy center: two
// CV_32FC1 maps (fixed = false) or CV_16SC2 + CV_16UC1 from cv::convertMaps, made once
// per size and shared by the cases (at 4K they take a second to make).
const std::pair<cv::Mat, cv::Mat>& cv_maps(int width, int height, bool fixed) {
  static std::map<std::tuple<int, int, bool>, std::pair<cv::Mat, cv::Mat>> maps;
  auto& m = maps[{width, height, fixed}];
  if (!m.first.empty()) return m;
  if (fixed) {
    const auto& f = cv_maps(width, height, false);
    cv::convertMaps(f.first, f.second, m.first, m.second, CV_16SC2);
    return m;
  }
  const divcam::model::Normalization norm(width, height);
  const divcam::model::DivisionModel lens(kAlpha);
  m.first.create(height, width, CV_32FC1);
  m.second.create(height, width, CV_32FC1);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const auto x = lens.distort(norm.to_normalized({u, v}));
      const auto p = x ? norm.to_pixel(*x) : divcam::model::Vec2(-10, -10);
      m.first.at<float>(v, u) = static_cast<float>(p.x());
      m.second.at<float>(v, u) = static_cast<float>(p.y());
    }
  return m;
}

divcam::image::FrameView view_of(const cv::Mat& m, PixelFormat format) {
  return {format, m.cols, m.rows, m.step, {m.data, m.step * m.rows}};
}

int cv_conversion(const Format& f) {
  if (f.output == PixelFormat::GREY) return cv::COLOR_YUV2GRAY_YUYV;
  return cv::COLOR_YUV2BGR_YUYV;
}

// divcam: the fastest kernels of this CPU; divcam_avx2: at most AVX2 (what an AVX2-only
// CPU runs, measured on any x86-64 with AVX2); divcam_neon: the NEON block kernels
// (aarch64 only); divcam_portable: the portable kernels.
remap::Kernels kernels_of(const std::string& impl) {
  if (impl == "divcam_avx2") return remap::Kernels::avx2;
  if (impl == "divcam_neon") return remap::Kernels::neon;
  if (impl == "divcam_portable") return remap::Kernels::portable;
  return remap::Kernels::fastest;
}

void run_case(benchmark::State& state, const std::string& impl, const Format& f, int width, int height,
              int threads) {
  cv::setNumThreads(threads);
  const cv::Mat& src = shared_mat(width, height, f.source_type, true);
  cv::Mat& dst = shared_mat(width, height, output_type(f.output), false);
  const std::size_t frame_bytes = src.step * src.rows;
  state.SetItemsProcessed(0);
  if (impl == "memcpy") {
    cv::Mat& copy = shared_mat(width, height, f.source_type, false);
    for (auto _ : state) {
      std::memcpy(copy.data, src.data, frame_bytes);
      benchmark::DoNotOptimize(copy.data);
      benchmark::ClobberMemory();
    }
  } else if (impl.starts_with("divcam")) {
    const remap::UndistortMap map(divcam::model::Normalization(width, height), divcam::model::DivisionModel(kAlpha));
    remap::ThreadPool pool(threads);
    const remap::RemapOptions options{remap::Interpolation::bilinear, &pool, 0, kernels_of(impl)};
    const remap::OutputImage target{f.output, {dst.data, dst.step * dst.rows}, dst.step};
    for (auto _ : state) {
      remap::remap(map, view_of(src, f.source), target, options);
      benchmark::ClobberMemory();
    }
    state.counters["lut_bytes_per_px"] = map.bytes_per_pixel();
  } else {
    const bool fixed = impl == "cv_fixed";
    const auto& [m1, m2] = cv_maps(width, height, fixed);
    const bool convert = f.source == PixelFormat::YUYV && f.output != PixelFormat::YUYV;
    cv::Mat converted;
    for (auto _ : state) {
      if (convert) {
        cv::cvtColor(src, converted, cv_conversion(f));
        cv::remap(converted, dst, m1, m2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      } else {
        cv::remap(src, dst, m1, m2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      }
      benchmark::ClobberMemory();
    }
    state.counters["lut_bytes_per_px"] = fixed ? 6.0 : 8.0;  // (2 int16 + 1 uint16) or 2 floats
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(width) * height);
  cv::setNumThreads(-1);
}

void lut_build(benchmark::State& state, int width, int height, divcam::model::Vec2 center) {
  const divcam::model::Normalization norm(width, height, center);
  const divcam::model::DivisionModel lens(kAlpha);
  double bytes = 0;
  for (auto _ : state) {
    const remap::UndistortMap map(norm, lens);
    bytes = static_cast<double>(map.lut_bytes());
    benchmark::DoNotOptimize(&map);
  }
  state.counters["lut_bytes_per_px"] = bytes / (static_cast<double>(width) * height);
  state.counters["lut_mib"] = bytes / (1 << 20);
}

const bool registered = [] {
  // One thread, two (the scaling the remap's pool must show) and all hardware threads.
  std::vector<int> thread_counts{1, 2};
  const int all = static_cast<int>(std::thread::hardware_concurrency());
  if (all > 2) thread_counts.push_back(all);
  const std::pair<int, int> sizes[] = {{1280, 720}, {1920, 1080}, {3840, 2160}};
  // Kernels::neon names the kernels of aarch64 (elsewhere it runs the portable ones).
#if defined(__aarch64__)
  const std::vector<std::string> impls{"divcam", "divcam_neon", "divcam_portable", "cv_fixed", "cv_float", "memcpy"};
#else
  const std::vector<std::string> impls{"divcam", "divcam_avx2", "divcam_portable", "cv_fixed", "cv_float", "memcpy"};
#endif
  for (auto [w, h] : sizes) {
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    for (const Format& f : kFormats)
      for (int threads : thread_counts) {
        for (const std::string& impl : impls) {
          const std::string name =
              "Remap/" + impl + "/" + f.name + "/" + size + "/threads:" + std::to_string(threads);
          auto* b = benchmark::RegisterBenchmark(name.c_str(),
                                                 [=](benchmark::State& s) { run_case(s, impl, f, w, h, threads); });
          b->Unit(benchmark::kMicrosecond);
          // One thread: its CPU time (the machine may be shared); more: wall time.
          if (threads > 1) b->UseRealTime();
        }
      }
    benchmark::RegisterBenchmark(("RemapLut/quadrant/" + size).c_str(),
                                 [=](benchmark::State& s) { lut_build(s, w, h, {0, 0}); })
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("RemapLut/decentered/" + size).c_str(),
                                 [=](benchmark::State& s) { lut_build(s, w, h, {3.5, -2.0}); })
        ->Unit(benchmark::kMillisecond);
  }
  return true;
}();

}  // namespace
