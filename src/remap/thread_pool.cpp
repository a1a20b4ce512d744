#include "divcam/remap/thread_pool.hpp"

#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <string>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include "divcam/core/error.hpp"

namespace divcam::remap {

// One run at a time (run_mutex): run_tasks() publishes the job under `mutex` and bumps
// `generation`; each worker takes tasks from `next` until none is left and then counts
// itself off in `busy`; the caller takes tasks too and returns once `busy` is 0, so no
// worker touches the job after run_tasks() has returned.
struct ThreadPool::State {
  std::mutex run_mutex;
  std::mutex mutex;
  std::condition_variable start;
  std::condition_variable done;
  std::uint64_t generation = 0;
  bool stopping = false;
  int busy = 0;  // workers not yet finished with the current job
  void (*call)(const void*, int) = nullptr;
  const void* task = nullptr;
  int tasks = 0;
  std::atomic<int> next{0};
  std::exception_ptr error;  // the job's first
  std::vector<std::thread> workers;

  void work() {
    for (int i; (i = next.fetch_add(1, std::memory_order_relaxed)) < tasks;) {
      try {
        call(task, i);
      } catch (...) {
        std::lock_guard lock(mutex);
        if (!error) error = std::current_exception();
        next.store(tasks, std::memory_order_relaxed);  // skip the tasks not yet started
      }
    }
  }

  void worker() {
    pthread_setname_np(pthread_self(), "divcam-remap");
    std::uint64_t seen = 0;
    for (;;) {
      {
        std::unique_lock lock(mutex);
        start.wait(lock, [&] { return stopping || generation != seen; });
        if (stopping) return;
        seen = generation;
      }
      work();
      std::lock_guard lock(mutex);
      if (--busy == 0) done.notify_one();
    }
  }

  void stop() {
    {
      std::lock_guard lock(mutex);
      stopping = true;
    }
    start.notify_all();
    for (auto& w : workers) w.join();
    workers.clear();
  }
};

ThreadPool::ThreadPool(int threads) : state_(std::make_unique<State>()) {
  if (threads < 0) throw Error("remap threads must be 0 (all) or positive, got " + std::to_string(threads));
  if (threads == 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  state_->workers.reserve(static_cast<std::size_t>(threads - 1));
  // The workers start with every signal blocked (a thread inherits its creator's mask):
  // a signal for the process goes to a thread of the program, never to a worker.
  sigset_t all, before;
  sigfillset(&all);
  pthread_sigmask(SIG_SETMASK, &all, &before);
  try {
    for (int i = 1; i < threads; ++i) state_->workers.emplace_back([s = state_.get()] { s->worker(); });
  } catch (const std::system_error& e) {
    pthread_sigmask(SIG_SETMASK, &before, nullptr);
    const auto started = state_->workers.size();
    state_->stop();
    throw Error("could not start remap thread " + std::to_string(started + 1) + " of " + std::to_string(threads) +
                ": " + e.what());
  }
  pthread_sigmask(SIG_SETMASK, &before, nullptr);
}

ThreadPool::~ThreadPool() { state_->stop(); }

int ThreadPool::threads() const { return static_cast<int>(state_->workers.size()) + 1; }

void ThreadPool::run_tasks(int tasks, void (*call)(const void*, int), const void* task) {
  State& s = *state_;
  std::lock_guard turn(s.run_mutex);
  if (s.workers.empty() || tasks < 2) {
    for (int i = 0; i < tasks; ++i) call(task, i);
    return;
  }
  {
    std::lock_guard lock(s.mutex);
    s.call = call;
    s.task = task;
    s.tasks = tasks;
    s.next.store(0, std::memory_order_relaxed);
    s.error = nullptr;
    s.busy = static_cast<int>(s.workers.size());
    ++s.generation;
  }
  s.start.notify_all();
  s.work();
  std::unique_lock lock(s.mutex);
  s.done.wait(lock, [&] { return s.busy == 0; });
  if (s.error) std::rethrow_exception(std::exchange(s.error, nullptr));
}

}  // namespace divcam::remap
