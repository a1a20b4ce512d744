// RailMeter::measure(frame, out) in the steady state of a stream allocates nothing: every
// heap allocation of the process is counted, through replaced global operators new and
// delete and, outside AddressSanitizer builds (which own malloc themselves), through
// glibc's malloc entry points, which OpenCV's cv::Mat uses directly.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "divcam/rails/rail_meter.hpp"
#include "divcam/synth/rails_scene.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define DIVCAM_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DIVCAM_COUNT_MALLOC 0
#endif
#endif
#ifndef DIVCAM_COUNT_MALLOC
#define DIVCAM_COUNT_MALLOC 1
#endif

namespace {

std::atomic<bool> counting{false};
std::atomic<long> news{0}, mallocs{0};

void* counted_new(std::size_t size) {
  if (counting.load(std::memory_order_relaxed)) news.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}

void* counted_aligned_new(std::size_t size, std::align_val_t alignment) {
  if (counting.load(std::memory_order_relaxed)) news.fetch_add(1, std::memory_order_relaxed);
  const std::size_t a = static_cast<std::size_t>(alignment);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}

}  // namespace

void* operator new(std::size_t size) { return counted_new(size); }
void* operator new[](std::size_t size) { return counted_new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return counted_new(size);
  } catch (const std::bad_alloc&) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept { return operator new(size, tag); }
void* operator new(std::size_t size, std::align_val_t alignment) { return counted_aligned_new(size, alignment); }
void* operator new[](std::size_t size, std::align_val_t alignment) { return counted_aligned_new(size, alignment); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

#if DIVCAM_COUNT_MALLOC
// glibc's allocator under its internal names; these definitions interpose on the public
// ones for the whole process and only count.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

namespace {
void count_malloc() {
  if (counting.load(std::memory_order_relaxed)) mallocs.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

void* malloc(std::size_t size) {
  count_malloc();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  count_malloc();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  count_malloc();
  return __libc_realloc(p, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  count_malloc();
  return __libc_memalign(alignment, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  count_malloc();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  count_malloc();
  void* p = __libc_memalign(alignment, size);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
}
#endif

namespace divcam::rails {
namespace {

TEST(RailMeterAllocation, TrackedFramesOfAStreamAllocateNothing) {
  // A short drive along the tracks: the sleepers and the ballast move under the rails,
  // and every frame has its own noise.
  synth::Camera camera;
  camera.lens = synth::DivisionLens{-0.2};
  std::vector<cv::Mat> frames;
  for (int k = 0; k < 4; ++k) {
    synth::RailsView view = synth::RailsView::cab();
    view.along += 0.13 * k;
    synth::Effects effects;
    effects.noise_sigma = 2.0;
    effects.seed = 40 + static_cast<std::uint64_t>(k);
    frames.push_back(synth::render_rails(camera, {}, view, effects).image);
  }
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
  int tracked = 0, ok = 0;
  std::array<double, kFrames> distances{};
  news = mallocs = 0;
  counting = true;
  for (int i = 0; i < kFrames; ++i) {
    meter.measure(frames[static_cast<std::size_t>(i) % frames.size()], m);
    tracked += m.tracked;
    ok += m.ok;
    distances[static_cast<std::size_t>(i)] = m.distance_m;
  }
  counting = false;
  EXPECT_EQ(tracked, kFrames);
  EXPECT_EQ(ok, kFrames);
  EXPECT_EQ(news.load(), 0) << "operator new calls over " << kFrames << " tracked frames";
#if DIVCAM_COUNT_MALLOC
  EXPECT_EQ(mallocs.load(), 0) << "malloc-family calls over " << kFrames << " tracked frames";
#endif
  for (const double d : distances) EXPECT_NEAR(d, 4.5, 0.01) << "the reused buffers hold the right rails";
}

// The counters see what they should: a sanity check of the replaced allocators.
TEST(RailMeterAllocation, TheCountersSeeAllocations) {
  static std::vector<int>* volatile vector;  // volatile: the allocations cannot be elided
  static void* volatile block;
  news = mallocs = 0;
  counting = true;
  vector = new std::vector<int>(100);
  block = std::malloc(64);
  cv::Mat mat(64, 64, CV_8UC1);
  counting = false;
  delete vector;
  std::free(block);
  EXPECT_GE(news.load(), 2);
#if DIVCAM_COUNT_MALLOC
  EXPECT_GE(mallocs.load(), 4) << "vector, its data, malloc and cv::Mat";
#endif
}

}  // namespace
}  // namespace divcam::rails
