// The daemon's counters and latency histograms, written by the pipeline threads without
// locks and rendered as Prometheus text for /metrics; every figure one thread writes and
// another reads is here, as an atomic.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace divcam::daemon {

// A fixed-bucket latency histogram (seconds), Prometheus style (cumulative on output).
class LatencyHistogram {
 public:
  static constexpr std::array<double, 10> kBounds{0.0005, 0.001, 0.002, 0.005, 0.01,
                                                  0.02,   0.05,  0.1,   0.2,   0.5};
  void observe(double seconds);
  void render(std::string& out, const std::string& name, const std::string& help) const;

 private:
  std::array<std::atomic<std::uint64_t>, kBounds.size() + 1> buckets_{};
  std::atomic<std::uint64_t> count_{0};
  std::atomic<std::uint64_t> sum_ns_{0};
};

enum class DropReason {
  queue_full,        // a newer frame arrived before processing took this one
  not_calibrated,    // no lens yet (calibrating from the board)
  processing_error,  // undistortion or measurement threw
  kCount
};

struct Metrics {
  std::atomic<std::uint64_t> frames_captured{0};
  std::atomic<std::uint64_t> frames_published{0};
  // Frames the processing thread finished (published, or kept back while calibrating):
  // the watchdog's sign of progress.
  std::atomic<std::uint64_t> frames_processed{0};
  // Frames published per second over the last second (the caller's thread, ServiceLoop).
  std::atomic<double> fps{0.0};
  std::atomic<std::uint64_t> rail_measurements{0};  // finished, trusted or not
  std::atomic<std::uint64_t> measurements_ok{0};
  std::array<std::atomic<std::uint64_t>, static_cast<std::size_t>(DropReason::kCount)> drops{};
  // Copied from the source's own counters (capture::SourceStats) after every read.
  std::atomic<std::uint64_t> source_sequence_gaps{0};
  std::atomic<std::uint64_t> source_corrupt{0};
  std::atomic<std::uint64_t> source_timeouts{0};
  std::atomic<std::uint64_t> source_reconnects{0};
  // When the newest frame was published: Unix time for /metrics, the monotonic clock for
  // /healthz (0: none yet).
  std::atomic<std::int64_t> last_frame_unix_ns{0};
  std::atomic<std::int64_t> last_frame_monotonic_ns{0};
  std::atomic<double> alpha{0.0};
  std::atomic<double> track_distance_m{0.0};
  std::atomic<double> track_distance_sigma_m{0.0};
  LatencyHistogram capture_to_publish;  // seconds from capture timestamp to publish
  LatencyHistogram undistort;
  LatencyHistogram measure;

  void drop(DropReason reason) { drops[static_cast<std::size_t>(reason)]++; }
  std::uint64_t dropped(DropReason reason) const {
    return drops[static_cast<std::size_t>(reason)].load();
  }
  // Every count of dropped frames by its name: the DropReasons, then the source's own
  // "source_gap" (frames it lost) and "source_corrupt"; /metrics and the summary list these.
  std::vector<std::pair<std::string, std::uint64_t>> drop_counts() const;
  std::string prometheus_text() const;
};

const char* name(DropReason reason);

}  // namespace divcam::daemon
