// remap::ThreadPool: every task once, on the caller and the workers at the same time,
// exceptions carried to the caller, concurrent callers taking turns, clean shutdown.
#include "divcam/remap/thread_pool.hpp"

#include <gtest/gtest.h>
#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "divcam/core/error.hpp"

namespace divcam::remap {
namespace {

// Counts how often each task ran.
struct Tally {
  explicit Tally(int tasks) : counts(static_cast<std::size_t>(tasks)) {}
  std::vector<std::atomic<int>> counts;
  void operator()(int i) const { const_cast<std::atomic<int>&>(counts[static_cast<std::size_t>(i)])++; }
  bool each(int times) const {
    for (const auto& c : counts)
      if (c.load() != times) return false;
    return true;
  }
};

TEST(ThreadPool, RunsEveryTaskExactlyOnce) {
  for (int threads : {1, 2, 3, 7})
    for (int tasks : {0, 1, 2, 5, 100}) {
      ThreadPool pool(threads);
      ASSERT_EQ(pool.threads(), threads);
      Tally tally(tasks);
      for (int round = 0; round < 50; ++round) pool.run(tasks, tally);
      EXPECT_TRUE(tally.each(50)) << threads << " threads, " << tasks << " tasks";
    }
}

TEST(ThreadPool, ZeroThreadsMeansOnePerHardwareThread) {
  EXPECT_EQ(ThreadPool(0).threads(), static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
}

TEST(ThreadPool, RejectsANegativeThreadCount) {
  try {
    ThreadPool pool(-1);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("got -1"), std::string::npos) << e.what();
  }
}

// Each of `threads` tasks waits until all have started: they can only finish when every
// thread of the pool, the caller's included, runs one at the same time. A pool that ran
// them one after the other would see the deadline pass instead (no hang). The workers
// are named, and block the signals that the test's thread (like gtest's) does not.
TEST(ThreadPool, TheCallerAndTheWorkersRunTasksAtTheSameTime) {
  for (int threads : {2, 3}) {
    ThreadPool pool(threads);
    std::atomic<int> started{0};
    std::atomic<bool> timed_out{false};
    std::vector<std::thread::id> ran_on(static_cast<std::size_t>(threads));
    std::vector<std::string> names(static_cast<std::size_t>(threads));
    std::vector<int> term_blocked(static_cast<std::size_t>(threads));
    pool.run(threads, [&](int i) {
      ran_on[static_cast<std::size_t>(i)] = std::this_thread::get_id();
      char name[16]{};
      pthread_getname_np(pthread_self(), name, sizeof name);
      names[static_cast<std::size_t>(i)] = name;
      sigset_t mask;
      pthread_sigmask(SIG_BLOCK, nullptr, &mask);
      term_blocked[static_cast<std::size_t>(i)] = sigismember(&mask, SIGTERM);
      started++;
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (started.load() < threads)
        if (std::chrono::steady_clock::now() > deadline) {
          timed_out = true;
          return;
        }
    });
    ASSERT_FALSE(timed_out) << threads << " threads: the tasks did not run at the same time";
    const std::set<std::thread::id> distinct(ran_on.begin(), ran_on.end());
    EXPECT_EQ(distinct.size(), static_cast<std::size_t>(threads));
    EXPECT_EQ(distinct.count(std::this_thread::get_id()), 1u) << "the calling thread ran none";
    int workers = 0;
    for (std::size_t i = 0; i < names.size(); ++i)
      if (ran_on[i] != std::this_thread::get_id()) {
        EXPECT_EQ(names[i], "divcam-remap");
        EXPECT_EQ(term_blocked[i], 1) << "a worker would take the process's SIGTERM";
        ++workers;
      }
    EXPECT_EQ(workers, threads - 1);
  }
}

// The first exception reaches the caller, tasks not yet started are skipped, and the
// pool runs the next job as if nothing had happened.
TEST(ThreadPool, CarriesATasksExceptionToTheCaller) {
  for (int threads : {1, 2, 3}) {
    ThreadPool pool(threads);
    std::atomic<int> ran{0};
    try {
      pool.run(1000, [&](int i) {
        ran++;
        if (i == 3) throw std::runtime_error("band 3 failed");
        std::this_thread::sleep_for(std::chrono::microseconds(50));
      });
      FAIL() << threads << " threads: no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "band 3 failed");
    }
    EXPECT_LT(ran.load(), 1000) << threads << " threads: the tasks after the failure still ran";
    Tally tally(40);
    pool.run(40, tally);
    EXPECT_TRUE(tally.each(1)) << threads << " threads, after an exception";
  }
}

TEST(ThreadPool, CallersOnSeveralThreadsTakeTurns) {
  ThreadPool pool(3);
  Tally a(64), b(64);
  std::thread other([&] {
    for (int round = 0; round < 200; ++round) pool.run(64, a);
  });
  for (int round = 0; round < 200; ++round) pool.run(64, b);
  other.join();
  EXPECT_TRUE(a.each(200));
  EXPECT_TRUE(b.each(200));
}

// Pools made and destroyed in quick succession, some never used, some right after a
// run: every destructor returns (the workers stop and are joined).
TEST(ThreadPool, ShutsDownCleanly) {
  for (int round = 0; round < 100; ++round) {
    ThreadPool pool(1 + round % 4);
    if (round % 2 == 0) {
      Tally tally(8);
      pool.run(8, tally);
      ASSERT_TRUE(tally.each(1));
    }
  }
}

}  // namespace
}  // namespace divcam::remap
