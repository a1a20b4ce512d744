// "No allocation per frame in steady state" (issue 8), checked on the running Node.
//
// This binary replaces the C allocator (glibc documents malloc, free, calloc, realloc,
// memalign, posix_memalign, aligned_alloc, valloc and pvalloc as the set to replace) with
// counting versions that forward to glibc's own. Counting malloc sees everything: C++'s
// operator new calls it, and so does cv::Mat (cv::fastMalloc). Each allocation is charged
// to the thread that made it, by the thread's name: the node names its pipeline threads
// divcam-capture, divcam-process and divcam-rails, and the remap's pool its workers
// divcam-remap. After warm-up frames the test counts
// over the next frames and expects zero in each; the first allocations found are printed with their
// call stacks (symbolize with addr2line -e BINARY when names are missing).
//
// A binary of its own, as the replaced allocator is process-wide; not built under the
// sanitizers, which bring their own allocator.
#include <execinfo.h>
#include <gtest/gtest.h>
#include <pthread.h>
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <opencv2/core.hpp>

#include "divcam/daemon/node.hpp"
#include "divcam/shm/producer.hpp"

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void* __libc_valloc(std::size_t);
void* __libc_pvalloc(std::size_t);
void __libc_free(void*);
}

namespace {

// -- the counting allocator ---------------------------------------------------------------

constexpr int kThreads = 64;
constexpr int kStacks = 8;
constexpr int kDepth = 24;

struct ThreadCount {
  std::atomic<bool> used{false};
  char name[16]{};
  std::atomic<std::uint64_t> count{0};
};

struct Stack {
  char thread[16]{};
  void* frames[kDepth]{};
  int depth = 0;
};

std::atomic<bool> g_counting{false};
ThreadCount g_threads[kThreads];
std::atomic_flag g_table_lock = ATOMIC_FLAG_INIT;
Stack g_stacks[kStacks];
std::atomic<int> g_stack_count{0};
thread_local bool t_inside = false;  // backtrace() and prctl() must not count themselves

bool traced_thread(const char* name) {
  return std::strcmp(name, "divcam-capture") == 0 || std::strcmp(name, "divcam-process") == 0 ||
         std::strcmp(name, "divcam-rails") == 0 || std::strcmp(name, "divcam-remap") == 0;
}

void count_allocation() {
  if (!g_counting.load(std::memory_order_relaxed) || t_inside) return;
  t_inside = true;
  char name[16]{};
  prctl(PR_GET_NAME, name);
  ThreadCount* entry = nullptr;
  while (g_table_lock.test_and_set(std::memory_order_acquire)) {
  }
  for (auto& t : g_threads) {
    if (!t.used.load(std::memory_order_relaxed)) {
      std::memcpy(t.name, name, sizeof name);
      t.used.store(true, std::memory_order_relaxed);
      entry = &t;
      break;
    }
    if (std::strcmp(t.name, name) == 0) {
      entry = &t;
      break;
    }
  }
  g_table_lock.clear(std::memory_order_release);
  if (entry) entry->count.fetch_add(1, std::memory_order_relaxed);
  if (traced_thread(name)) {
    const int i = g_stack_count.fetch_add(1);
    if (i < kStacks) {
      std::memcpy(g_stacks[i].thread, name, sizeof name);
      g_stacks[i].depth = backtrace(g_stacks[i].frames, kDepth);
    }
  }
  t_inside = false;
}

std::uint64_t allocations_in(const char* thread) {
  for (const auto& t : g_threads)
    if (t.used.load() && std::strcmp(t.name, thread) == 0) return t.count.load();
  return 0;
}

void reset_counts() {
  for (auto& t : g_threads) t.count = 0;
  g_stack_count = 0;
}

std::string report() {
  std::string out;
  for (const auto& t : g_threads)
    if (t.used.load() && t.count.load() > 0)
      out += std::string("  ") + t.name + ": " + std::to_string(t.count.load()) + "\n";
  return out.empty() ? "  none\n" : out;
}

// Threads of this process named `name` now (/proc/self/task/*/comm).
int threads_named(const std::string& name) {
  int n = 0;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task")) {
    std::ifstream comm(task.path() / "comm");
    std::string line;
    if (std::getline(comm, line) && line == name) ++n;
  }
  return n;
}

void print_stacks() {
  const int n = std::min(g_stack_count.load(), kStacks);
  for (int i = 0; i < n; ++i) {
    std::fprintf(stderr, "allocation %d in %s:\n", i + 1, g_stacks[i].thread);
    backtrace_symbols_fd(g_stacks[i].frames, g_stacks[i].depth, STDERR_FILENO);
  }
}

}  // namespace

extern "C" {
void* malloc(std::size_t size) {
  count_allocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  count_allocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  count_allocation();
  return __libc_realloc(p, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  count_allocation();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  count_allocation();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  count_allocation();
  void* p = __libc_memalign(alignment, size);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
void* valloc(std::size_t size) {
  count_allocation();
  return __libc_valloc(size);
}
void* pvalloc(std::size_t size) {
  count_allocation();
  return __libc_pvalloc(size);
}
void free(void* p) { __libc_free(p); }
}

namespace divcam::daemon {
namespace {

struct Case {
  const char* name;
  const char* source;  // a synth: URI
  const char* format;  // [undistort] format
  bool rails;
  bool lossless = false;  // replays: the capture side waits for processing instead of dropping
  int threads = 1;        // [undistort] threads
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

// The counter itself: operator new, a std::string past its inline buffer and cv::Mat
// (cv::fastMalloc) in a thread named like the pipeline's are all seen; nothing is counted
// while counting is off.
TEST(AllocationCounter, SeesNewMallocAndOpenCvInANamedThread) {
  std::uint64_t by_new = 0, by_string = 0, by_mat = 0, while_off = 0;
  std::thread([&] {
    pthread_setname_np(pthread_self(), "divcam-process");
    const auto counted = [](auto allocate) {
      reset_counts();
      g_counting = true;
      allocate();
      g_counting = false;
      return allocations_in("divcam-process");
    };
    const auto mat = [] { cv::Mat m(64, 64, CV_8UC1); };
    mat();  // OpenCV's first use in a thread sets up its thread-local state
    by_new = counted([] {
      int* volatile i = new int(1);  // volatile: the compiler may not elide the pair
      delete i;
    });
    by_string = counted([] {
      std::string s(100, 'x');
      const char* volatile text = s.c_str();
      (void)text;
    });
    by_mat = counted(mat);
    reset_counts();
    mat();
    while_off = allocations_in("divcam-process");
  }).join();
  EXPECT_EQ(by_new, 1u);
  EXPECT_EQ(by_string, 1u);
  EXPECT_GE(by_mat, 1u);  // the pixels, and OpenCV's bookkeeping of them
  EXPECT_EQ(while_off, 0u);
  reset_counts();
}

class SteadyStateAllocation : public ::testing::TestWithParam<Case> {};

// The synthetic camera renders `loop` frames once and then repeats them, so the source
// itself allocates nothing once they are rendered.
TEST_P(SteadyStateAllocation, NoAllocationPerFrameInThePipelineThreads) {
  const Case& c = GetParam();
  void* prime[1];
  backtrace(prime, 1);  // loads libgcc's unwinder now, not inside the allocator

  constexpr std::uint64_t kWarmup = 45, kCounted = 60;
  Config config;
  config.source.uri = c.source;
  config.source.lossless = c.lossless;
  config.calibration.alpha = -0.2;  // the synthetic lens
  config.undistort.format = c.format;
  config.undistort.threads = c.threads;
  config.rails.enabled = c.rails;
  config.publish.shm_name = "divcam-alloc-test-" + std::to_string(getpid());
  config.http.enabled = false;  // its server thread is not part of the pipeline

  block_signals();
  Node node(config);
  NodeSummary summary;
  std::thread runner([&] {
    pthread_setname_np(pthread_self(), "node-run");  // signals, STATUS=, watchdog: reported, not per frame
    summary = node.run();
  });

  const auto published = [&] { return node.metrics().frames_published.load(); };
  const auto wait_for = [&](std::uint64_t frames) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (published() < frames && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    return published() >= frames;
  };
  const bool warmed = wait_for(kWarmup);
  reset_counts();
  const std::uint64_t first = published();
  const std::uint64_t measured_before = node.metrics().rail_measurements.load();
  g_counting = true;
  const bool counted = wait_for(first + kCounted);
  g_counting = false;
  const std::uint64_t frames = published() - first;
  const std::uint64_t measured = node.metrics().rail_measurements.load() - measured_before;
  const int remap_threads = threads_named("divcam-remap");
  kill(getpid(), SIGTERM);  // blocked everywhere: Node::run takes it with sigtimedwait
  runner.join();
  shm::Producer::remove(config.publish.shm_name);

  ASSERT_TRUE(warmed && counted) << "the node published only " << published() << " frames; stopped: "
                                 << summary.stop_reason;
  const std::uint64_t capture = allocations_in("divcam-capture");
  const std::uint64_t processing = allocations_in("divcam-process");
  const std::uint64_t rails = allocations_in("divcam-rails");
  const std::uint64_t remap_workers = allocations_in("divcam-remap");
  std::printf("%s: allocations over %llu frames, by thread:\n%s", c.name, static_cast<unsigned long long>(frames),
              report().c_str());
  if (capture + processing + rails + remap_workers > 0) print_stacks();
  EXPECT_EQ(processing, 0u) << "allocations in the processing thread over " << frames << " frames";
  EXPECT_EQ(capture, 0u) << "allocations in the capture thread over " << frames << " frames";
  EXPECT_EQ(rails, 0u) << "allocations in the rails thread over " << measured << " measurements";
  EXPECT_EQ(remap_workers, 0u) << "allocations in the remap's workers over " << frames << " frames";
  EXPECT_EQ(remap_threads, c.threads - 1) << "the remap's workers while the node ran";
  if (c.rails) {
    EXPECT_GT(measured, 0u) << "no rail measurement while counting: the rails thread was not exercised";
    EXPECT_GT(summary.measurements_ok, 0u) << "the rails were never measured: the rails path was not exercised";
  }
}

INSTANTIATE_TEST_SUITE_P(
    Pipeline, SteadyStateAllocation,
    ::testing::Values(Case{"YuyvToGreyNoRails", "synth:rails?size=640x360&fps=60&loop=30&motion=0", "GREY", false},
                      Case{"YuyvToBgrNoRails", "synth:rails?size=640x360&fps=60&loop=30&motion=0", "BGR24", false},
                      Case{"GreyToGreyNoRails", "synth:rails?size=640x360&fps=60&loop=30&format=GREY", "GREY", false},
                      Case{"FullHdYuyvToGreyNoRails", "synth:rails?size=1920x1080&fps=30&loop=8&motion=0&supersampling=1",
                           "GREY", false},
                      Case{"YuyvToYuyvNoRails", "synth:rails?size=640x360&fps=60&loop=30&motion=0", "YUYV", false},
                      Case{"YuyvToGreyWithRails", "synth:rails?size=640x360&fps=60&loop=30&motion=0", "GREY", true},
                      Case{"MovingYuyvToGreyWithRails", "synth:rails?size=640x360&fps=60&loop=30", "GREY", true},
                      Case{"LosslessYuyvToGreyWithRails", "synth:rails?size=640x360&fps=60&loop=30", "GREY", true, true},
                      Case{"TwoRemapThreadsYuyvToGrey", "synth:rails?size=640x360&fps=60&loop=30&motion=0", "GREY", false,
                           false, 2},
                      Case{"TwoRemapThreadsYuyvToBgrWithRails", "synth:rails?size=640x360&fps=60&loop=30", "BGR24", true,
                           false, 2}),
    [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace divcam::daemon
