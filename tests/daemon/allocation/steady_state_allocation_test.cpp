// No allocation per frame in steady state, checked on the running Node: every heap
// allocation of the process is counted and charged to the thread that made it, by the
// thread's name (support/allocation_counter.hpp). The node names its pipeline threads
// divcam-capture, divcam-process and divcam-rails, and the remap's pool its workers
// divcam-remap. After warm-up frames the test counts over the next frames and expects zero
// in each; the first allocations found are printed with their call stacks.
//
// A binary of its own, as the replaced allocator is process-wide; not built under the
// sanitizers, which bring their own allocator.
#include <gtest/gtest.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <opencv2/core.hpp>

#include "divcam/daemon/node.hpp"
#include "divcam/shm/producer.hpp"
#include "support/allocation_counter.hpp"

namespace {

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

}  // namespace

namespace divcam::daemon {
namespace {

using test_support::allocations_by_thread;
using test_support::allocations_in;
using test_support::start_counting;
using test_support::stop_counting;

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
      start_counting();
      allocate();
      stop_counting();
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
    start_counting();
    stop_counting();
    mat();
    while_off = allocations_in("divcam-process");
  }).join();
  EXPECT_EQ(by_new, 1u);
  EXPECT_EQ(by_string, 1u);
  EXPECT_GE(by_mat, 1u);  // the pixels, and OpenCV's bookkeeping of them
  EXPECT_EQ(while_off, 0u);
}

class SteadyStateAllocation : public ::testing::TestWithParam<Case> {};

// The synthetic camera renders `loop` frames once and then repeats them, so the source
// itself allocates nothing once they are rendered.
TEST_P(SteadyStateAllocation, NoAllocationPerFrameInThePipelineThreads) {
  const Case& c = GetParam();
  test_support::keep_stacks_of_threads("divcam-");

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
  const std::uint64_t first = published();
  const std::uint64_t measured_before = node.metrics().rail_measurements.load();
  start_counting();
  const bool counted = wait_for(first + kCounted);
  stop_counting();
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
              allocations_by_thread().c_str());
  if (capture + processing + rails + remap_workers > 0) test_support::print_stacks();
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
