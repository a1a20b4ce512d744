// Shared memory (docs/shm-protocol.md): wake-up latency from commit to a waiting
// consumer, 1080p at 60 fps with 4 consumers (the daemon's budget: p99 < 1 ms, < 1 core),
// for the publishing alone and for the whole daemon pipeline, unpaced throughput, and the
// commit cost with a stopped consumer (it must not matter).
#include <benchmark/benchmark.h>
#include <dirent.h>
#include <linux/futex.h>
#include <pthread.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "divcam/daemon/node.hpp"
#include "divcam/shm/consumer.hpp"
#include "divcam/shm/producer.hpp"

namespace {

using namespace std::chrono_literals;
using divcam::shm::Consumer;
using divcam::shm::Producer;

std::int64_t clock_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::string bench_name(const char* what) {
  return "divcam-bench-" + std::to_string(getpid()) + "-" + what;
}

divcam::shm::ProducerConfig config_1080p(std::uint32_t slots) {
  divcam::shm::ProducerConfig c;
  c.slots = slots;
  c.width = 1920;
  c.height = 1080;
  c.format = divcam::image::PixelFormat::BGR24;
  return c;
}

double percentile(std::vector<std::int64_t> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return static_cast<double>(v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))]);
}

// Consumer threads, each with its own read-only mapping, reading every frame (with or
// without the pixels) until stopped; they record commit->wake-up latencies.
class ConsumerThreads {
 public:
  ConsumerThreads(const std::string& name, int count, bool pixels) {
    for (int i = 0; i < count; ++i) consumers_.push_back(std::make_unique<Worker>(name));
    for (auto& w : consumers_)
      w->thread = std::thread([this, &w = *w, pixels] { run(w, pixels); });
    for (auto& w : consumers_)
      while (!w->ready.load()) std::this_thread::yield();
  }
  ~ConsumerThreads() { stop(); }
  void stop() {
    stop_.store(true);
    for (auto& w : consumers_)
      if (w->thread.joinable()) w->thread.join();
  }
  std::vector<std::int64_t> latencies() const {
    std::vector<std::int64_t> all;
    for (const auto& w : consumers_) all.insert(all.end(), w->latency.begin(), w->latency.end());
    return all;
  }
  std::uint64_t frames() const {
    std::uint64_t n = 0;
    for (const auto& w : consumers_) n += w->consumer.stats().frames;
    return n;
  }
  std::uint64_t missed() const {
    std::uint64_t n = 0;
    for (const auto& w : consumers_) n += w->consumer.stats().missed;
    return n;
  }
  double cpu_seconds() const {
    double s = 0;
    for (const auto& w : consumers_) s += w->cpu_s;
    return s;
  }

 private:
  struct Worker {
    explicit Worker(const std::string& name) : consumer(Consumer::attach(name)) {}
    Consumer consumer;
    std::thread thread;
    std::atomic<bool> ready{false};
    std::vector<std::int64_t> latency;
    double cpu_s = 0;
  };
  void run(Worker& w, bool pixels) {
    w.latency.reserve(1 << 16);
    divcam::shm::ReceivedFrame frame;
    divcam::shm::FrameRecord record;
    w.ready.store(true);
    const std::int64_t cpu0 = clock_ns(CLOCK_THREAD_CPUTIME_ID);
    while (!stop_.load(std::memory_order_relaxed)) {
      bool got = false;
      std::int64_t published = 0;
      if (pixels) {
        got = w.consumer.next(frame, 20ms);
        published = frame.frame.publish_ns;
      } else {
        got = w.consumer.read(divcam::shm::ReadMode::Next, 20ms, record, {});
        published = record.frame.publish_ns;
      }
      if (got) w.latency.push_back(clock_ns(CLOCK_MONOTONIC) - published);
    }
    w.cpu_s = 1e-9 * static_cast<double>(clock_ns(CLOCK_THREAD_CPUTIME_ID) - cpu0);
  }
  std::vector<std::unique_ptr<Worker>> consumers_;
  std::atomic<bool> stop_{false};
};

// Commit -> consumer wake-up latency, frames every 1 ms, consumers sleeping in FUTEX_WAIT.
void BM_ShmWakeLatency(benchmark::State& state) {
  const std::string name = bench_name("latency");
  const int consumers = static_cast<int>(state.range(0));
  {
    Producer p = Producer::create(name, config_1080p(4));
    ConsumerThreads threads(name, consumers, false);
    for (auto _ : state) {
      p.begin_frame();
      p.commit_frame({clock_ns(CLOCK_MONOTONIC), 0, 0.0, 0});
      std::this_thread::sleep_for(1ms);
    }
    threads.stop();
    const auto latency = threads.latencies();
    state.counters["p50_us"] = 1e-3 * percentile(latency, 0.50);
    state.counters["p99_us"] = 1e-3 * percentile(latency, 0.99);
    state.counters["max_us"] = 1e-3 * percentile(latency, 1.0);
    state.counters["wakeups"] = static_cast<double>(latency.size());
  }
  Producer::remove(name);
}
BENCHMARK(BM_ShmWakeLatency)->Arg(1)->Arg(4)->Iterations(2000)->UseRealTime();

// The floor for BM_ShmWakeLatency on this machine, measured the same way: N threads
// sleeping in FUTEX_WAIT on one word of a shared mapping (a shared futex, as consumers in
// other processes need), woken every 1 ms by FUTEX_WAKE, with no header, seqlock or record
// copy. What its tail shows is the scheduler's and the hypervisor's, and is in the
// shared-memory numbers too.
void BM_BareFutexWakeLatency(benchmark::State& state) {
  const int waiters = static_cast<int>(state.range(0));
  void* page = mmap(nullptr, 4096, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (page == MAP_FAILED) return state.SkipWithError("mmap failed");
  auto& word = *new (page) std::atomic<std::uint32_t>(0);
  std::atomic<std::int64_t> woken_at_ns{0};
  std::atomic<bool> stop{false};
  std::vector<std::vector<std::int64_t>> latency(static_cast<std::size_t>(waiters));
  std::vector<std::thread> threads;
  std::atomic<int> ready{0};
  for (int i = 0; i < waiters; ++i)
    threads.emplace_back([&, i] {
      auto& mine = latency[static_cast<std::size_t>(i)];
      mine.reserve(1 << 16);
      std::uint32_t seen = word.load();
      ready++;
      while (!stop.load()) {
        const timespec timeout{0, 20'000'000};
        syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAIT, seen, &timeout, nullptr, 0);
        const std::uint32_t now = word.load();
        if (now != seen) {
          mine.push_back(clock_ns(CLOCK_MONOTONIC) - woken_at_ns.load());
          seen = now;
        }
      }
    });
  while (ready.load() < waiters) std::this_thread::yield();
  for (auto _ : state) {
    woken_at_ns = clock_ns(CLOCK_MONOTONIC);
    word++;
    syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAKE, INT32_MAX, nullptr, nullptr, 0);
    std::this_thread::sleep_for(1ms);
  }
  stop = true;
  for (auto& t : threads) t.join();
  munmap(page, 4096);
  std::vector<std::int64_t> all;
  for (const auto& l : latency) all.insert(all.end(), l.begin(), l.end());
  state.counters["p50_us"] = 1e-3 * percentile(all, 0.50);
  state.counters["p99_us"] = 1e-3 * percentile(all, 0.99);
  state.counters["max_us"] = 1e-3 * percentile(all, 1.0);
  state.counters["wakeups"] = static_cast<double>(all.size());
}
BENCHMARK(BM_BareFutexWakeLatency)->Arg(1)->Arg(4)->Iterations(2000)->UseRealTime();

// How long this machine pauses a thread that never sleeps: one thread reads the clock in
// a loop for 5 s and counts the gaps. On a virtual machine they are the host
// descheduling the virtual CPU; every latency tail above contains them.
void BM_MachinePauses(benchmark::State& state) {
  for (auto _ : state) {
    const std::int64_t start = clock_ns(CLOCK_MONOTONIC);
    std::int64_t last = start, paused = 0, longest = 0, now = start;
    int over_1ms = 0, over_5ms = 0;
    while ((now = clock_ns(CLOCK_MONOTONIC)) - start < 5'000'000'000) {
      const std::int64_t gap = now - last;
      if (gap > 200'000) paused += gap;
      over_1ms += gap > 1'000'000;
      over_5ms += gap > 5'000'000;
      longest = std::max(longest, gap);
      last = now;
    }
    state.counters["paused_percent"] = 100.0 * static_cast<double>(paused) / static_cast<double>(now - start);
    state.counters["pauses_over_1ms"] = over_1ms;
    state.counters["pauses_over_5ms"] = over_5ms;
    state.counters["longest_ms"] = 1e-6 * static_cast<double>(longest);
  }
}
BENCHMARK(BM_MachinePauses)->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);

// 1080p BGR at 60 fps with 4 consumers copying every frame: the producer's CPU per frame
// for writing the pixels into the slot (standing in for the remap's stores) and
// committing, in cores, and what the consumers got.
void BM_Shm1080p60fps4Consumers(benchmark::State& state) {
  const std::string name = bench_name("1080p60");
  {
    Producer p = Producer::create(name, config_1080p(4));
    std::vector<std::uint8_t> image(p.header().pixel_capacity, 0x5A);
    ConsumerThreads threads(name, 4, true);
    double commit_cpu_ns = 0, frame_cpu_ns = 0;
    const std::int64_t wall0 = clock_ns(CLOCK_MONOTONIC);
    auto next = std::chrono::steady_clock::now();
    for (auto _ : state) {
      const std::int64_t cpu0 = clock_ns(CLOCK_THREAD_CPUTIME_ID);
      const auto slot = p.begin_frame();
      std::memcpy(slot.pixels, image.data(), image.size());
      const std::int64_t cpu1 = clock_ns(CLOCK_THREAD_CPUTIME_ID);
      p.commit_frame({clock_ns(CLOCK_MONOTONIC), 0, 0.0, 0});
      const std::int64_t cpu2 = clock_ns(CLOCK_THREAD_CPUTIME_ID);
      commit_cpu_ns += static_cast<double>(cpu2 - cpu1);
      frame_cpu_ns += static_cast<double>(cpu2 - cpu0);
      next += std::chrono::microseconds(16667);
      std::this_thread::sleep_until(next);
    }
    const double wall_s = 1e-9 * static_cast<double>(clock_ns(CLOCK_MONOTONIC) - wall0);
    std::this_thread::sleep_for(50ms);  // let the consumers finish the last frame
    threads.stop();
    const auto frames = static_cast<double>(state.iterations());
    const auto latency = threads.latencies();
    state.counters["fps"] = frames / wall_s;
    state.counters["commit_cpu_us"] = 1e-3 * commit_cpu_ns / frames;
    state.counters["producer_cpu_us_per_frame"] = 1e-3 * frame_cpu_ns / frames;
    state.counters["producer_cores"] = 1e-9 * frame_cpu_ns / wall_s;
    state.counters["consumer_cores"] = threads.cpu_seconds() / wall_s;
    state.counters["frames_received"] = static_cast<double>(threads.frames());
    state.counters["frames_missed"] = static_cast<double>(threads.missed());
    state.counters["copy_done_p99_us"] = 1e-3 * percentile(latency, 0.99);
  }
  Producer::remove(name);
}
BENCHMARK(BM_Shm1080p60fps4Consumers)->Iterations(180)->UseRealTime()->Unit(benchmark::kMillisecond);

// Unpaced: how many 1080p frames per second the producer commits (pixels written) while 4
// consumers copy; a consumer that falls behind only counts missed frames.
void BM_Shm1080pThroughput4Consumers(benchmark::State& state) {
  const std::string name = bench_name("1080p-max");
  {
    Producer p = Producer::create(name, config_1080p(8));
    std::vector<std::uint8_t> image(p.header().pixel_capacity, 0xA5);
    ConsumerThreads threads(name, 4, true);
    for (auto _ : state) {
      const auto slot = p.begin_frame();
      std::memcpy(slot.pixels, image.data(), image.size());
      p.commit_frame({clock_ns(CLOCK_MONOTONIC), 0, 0.0, 0});
    }
    threads.stop();
    state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                               benchmark::Counter::kIsRate);
    state.counters["received_per_consumer"] = static_cast<double>(threads.frames()) / 4;
    state.counters["missed_per_consumer"] = static_cast<double>(threads.missed()) / 4;
  }
  Producer::remove(name);
}
BENCHMARK(BM_Shm1080pThroughput4Consumers)->UseRealTime()->Unit(benchmark::kMillisecond);

// CPU time (ns) of this process's threads with these names, by thread id: the scheduler's
// own account (/proc/self/task/TID/schedstat), exact to the nanosecond.
struct ThreadCpu {
  std::string name;
  std::int64_t ns = 0;
};
std::map<long, ThreadCpu> thread_cpu_ns(const std::vector<std::string>& names) {
  std::map<long, ThreadCpu> out;
  DIR* dir = opendir("/proc/self/task");
  if (!dir) return out;
  while (const dirent* entry = readdir(dir)) {
    if (entry->d_name[0] == '.') continue;
    const std::string task = std::string("/proc/self/task/") + entry->d_name;
    std::string comm;
    std::getline(std::ifstream(task + "/comm"), comm);
    if (std::find(names.begin(), names.end(), comm) == names.end()) continue;
    std::int64_t ns = 0;
    if (std::ifstream(task + "/schedstat") >> ns) out[std::stol(entry->d_name)] = {comm, ns};
  }
  closedir(dir);
  return out;
}

// The whole daemon at 1080p 60 fps: daemon::Node on the synthetic camera (YUYV, rendered
// once and repeated at 60 fps), undistorted straight into the shared-memory slot, the rails
// measured on the distorted frame, with 4 consumer threads copying every frame. The
// daemon's cost is the CPU time of the node's threads (capture, processing and the thread
// that runs it, and the remap's workers) over 5 s of steady state, in cores. Args: output
// format (0 GREY, 1 BGR24), rails (0 off, 1 on), rails.max_rate_hz (0: as often as they keep
// up), undistort.threads (the processing thread and threads - 1 remap workers).
void BM_Daemon1080p60fps4Consumers(benchmark::State& state) {
  const bool bgr = state.range(0) != 0;
  const bool rails = state.range(1) != 0;
  const auto rails_max_hz = static_cast<double>(state.range(2));
  divcam::daemon::Config config;
  config.source.uri = "synth:rails?size=1920x1080&fps=60&loop=20&motion=0";
  config.calibration.alpha = -0.2;
  config.undistort.format = bgr ? "BGR24" : "GREY";
  config.undistort.threads = static_cast<int>(state.range(3));
  config.rails.enabled = rails;
  config.rails.max_rate_hz = rails_max_hz;
  config.publish.shm_name = bench_name("daemon");
  config.http.enabled = false;
  config.logging.level = "warn";
  const std::vector<std::string> node_threads{"divcam-capture", "divcam-process", "divcam-rails", "divcam-remap",
                                              "node-run"};

  for (auto _ : state) {
    divcam::daemon::Node node(config);
    std::thread runner([&] {
      pthread_setname_np(pthread_self(), "node-run");
      divcam::daemon::block_signals();  // here only: SIGTERM to this thread stops the node
      node.run();
    });
    const auto& m = node.metrics();
    // Steady state: the frames are rendered (the source no longer waits for the renderer)
    // and the catch-up burst after them is over: 1 s of 60 fps +- 2 frames in every 100 ms.
    const auto give_up = std::chrono::steady_clock::now() + 120s;
    int steady = 0;
    std::uint64_t last = m.frames_captured;
    while (steady < 10 && std::chrono::steady_clock::now() < give_up) {
      std::this_thread::sleep_for(100ms);
      const std::uint64_t now = m.frames_captured;
      steady = (now - last >= 4 && now - last <= 8 && m.frames_published > 0) ? steady + 1 : 0;
      last = now;
    }
    if (steady < 10) {
      pthread_kill(runner.native_handle(), SIGTERM);
      runner.join();
      state.SkipWithError("the node did not reach 60 fps");
      break;
    }
    {
      ConsumerThreads consumers(config.publish.shm_name, 4, true);
      const auto cpu0 = thread_cpu_ns(node_threads);
      const std::uint64_t published0 = m.frames_published, dropped0 = m.dropped(divcam::daemon::DropReason::queue_full);
      const std::uint64_t measured0 = m.rail_measurements;
      const std::int64_t wall0 = clock_ns(CLOCK_MONOTONIC);
      std::this_thread::sleep_for(5s);
      const auto cpu1 = thread_cpu_ns(node_threads);
      const double wall_s = 1e-9 * static_cast<double>(clock_ns(CLOCK_MONOTONIC) - wall0);
      const auto frames = static_cast<double>(m.frames_published - published0);
      std::int64_t cpu_ns = 0;
      std::map<std::string, std::int64_t> by_thread;
      for (const auto& [tid, t] : cpu1)
        if (const auto it = cpu0.find(tid); it != cpu0.end()) {
          cpu_ns += t.ns - it->second.ns;
          by_thread[t.name] += t.ns - it->second.ns;
        }
      std::this_thread::sleep_for(50ms);
      consumers.stop();
      const auto latency = consumers.latencies();
      state.counters["fps"] = frames / wall_s;
      state.counters["daemon_cores"] = 1e-9 * static_cast<double>(cpu_ns) / wall_s;
      state.counters["daemon_cpu_ms_per_frame"] = 1e-6 * static_cast<double>(cpu_ns) / frames;
      state.counters["capture_ms_per_frame"] = 1e-6 * static_cast<double>(by_thread["divcam-capture"]) / frames;
      state.counters["processing_ms_per_frame"] = 1e-6 * static_cast<double>(by_thread["divcam-process"]) / frames;
      state.counters["remap_workers_ms_per_frame"] = 1e-6 * static_cast<double>(by_thread["divcam-remap"]) / frames;
      state.counters["rail_measurements_per_s"] = static_cast<double>(m.rail_measurements - measured0) / wall_s;
      state.counters["rails_ms_per_frame"] = 1e-6 * static_cast<double>(by_thread["divcam-rails"]) / frames;
      state.counters["dropped"] = static_cast<double>(m.dropped(divcam::daemon::DropReason::queue_full) - dropped0);
      state.counters["received_per_consumer"] = static_cast<double>(consumers.frames()) / 4;
      state.counters["missed_per_consumer"] = static_cast<double>(consumers.missed()) / 4;
      state.counters["consumer_cores"] = consumers.cpu_seconds() / wall_s;
      state.counters["copy_done_p99_us"] = 1e-3 * percentile(latency, 0.99);
    }
    pthread_kill(runner.native_handle(), SIGTERM);
    runner.join();
  }
  Producer::remove(config.publish.shm_name);
}
BENCHMARK(BM_Daemon1080p60fps4Consumers)
    ->ArgNames({"bgr", "rails", "rails_max_hz", "remap_threads"})
    ->Args({0, 0, 0, 1})
    ->Args({0, 1, 0, 1})
    ->Args({0, 1, 15, 1})
    ->Args({1, 1, 15, 1})
    ->Args({1, 1, 15, 2})
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);

// begin_frame + commit_frame (no pixels) with no consumer, and with a consumer process
// that is stopped with SIGSTOP: the producer's rate must be the same.
void BM_ShmCommit(benchmark::State& state) {
  const std::string name = bench_name("commit");
  const bool stopped_consumer = state.range(0) != 0;
  {
    Producer p = Producer::create(name, config_1080p(4));
    pid_t child = -1;
    if (stopped_consumer) {
      int ready[2];
      if (pipe(ready) != 0) return state.SkipWithError("pipe failed");
      child = fork();
      if (child == 0) {
        Consumer c = Consumer::attach(name);
        divcam::shm::FrameRecord r;
        c.read(divcam::shm::ReadMode::Next, 0ns, r, {});
        if (write(ready[1], "x", 1) != 1) _exit(1);
        for (;;) c.read(divcam::shm::ReadMode::Next, -1ns, r, {});
      }
      char x;
      if (read(ready[0], &x, 1) != 1) return state.SkipWithError("consumer did not start");
      kill(child, SIGSTOP);
      close(ready[0]);
      close(ready[1]);
    }
    for (auto _ : state) {
      p.begin_frame();
      benchmark::DoNotOptimize(p.commit_frame({}));
    }
    state.counters["commits_per_s"] =
        benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
    if (child > 0) {
      kill(child, SIGKILL);
      waitpid(child, nullptr, 0);
    }
  }
  Producer::remove(name);
}
BENCHMARK(BM_ShmCommit)->ArgName("stopped_consumer")->Arg(0)->Arg(1)->UseRealTime();

}  // namespace
