// The remap's own threads: persistent workers that share the row bands of each frame
// with the calling thread. Created once (they start here and stop in the destructor), a
// pool then runs a frame without allocating and without starting a thread, which
// cv::parallel_for_ (a job allocated per call) does not give.
#pragma once

#include <memory>

namespace divcam::remap {

class ThreadPool {
 public:
  // `threads` in all, the thread that calls run() included: threads - 1 workers start
  // here, named divcam-remap. 0 means one per hardware thread. Throws divcam::Error when
  // threads < 0 or a worker cannot start.
  explicit ThreadPool(int threads);
  // Stops the workers and joins them; no run() may be in progress.
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const;

  // Calls task(i) for every i in [0, tasks), each once, on the calling thread and the
  // workers, and returns when every call has returned. Tasks are handed out in order,
  // one at a time, to whichever thread is free. When a task throws, the tasks not yet
  // started are skipped and the first exception is rethrown here. Calls from several
  // threads at once take turns.
  template <class Task>
  void run(int tasks, const Task& task) {
    run_tasks(tasks, [](const void* t, int i) { (*static_cast<const Task*>(t))(i); }, &task);
  }

 private:
  void run_tasks(int tasks, void (*call)(const void*, int), const void* task);

  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace divcam::remap
