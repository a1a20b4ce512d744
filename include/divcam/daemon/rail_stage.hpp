// The rail measurement (Eq. 28 on the distorted frame) as a stage of its own, so that a
// measurement slower than the frame interval never holds back the undistorted stream.
//
// Live sources: the processing thread offers each frame's grey image; the stage copies
// one to measure on its own thread ("divcam-rails") and one to measure next, and skips
// the rest. Every published frame then carries the newest finished measurement, flagged
// DIVCAM_SHM_MEAS_FROM_EARLIER_FRAME when it was taken on an earlier frame.
// Lossless sources (replays): every frame is measured on the caller's thread, before it
// is published, so a replay gives the same distances however fast the machine is.
#pragma once

#include <array>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <thread>

#include "divcam/daemon/config.hpp"
#include "divcam/daemon/metrics.hpp"
#include "divcam/model/types.hpp"
#include "divcam/rails/rail_meter.hpp"
#include "divcam/shm_abi.h"

namespace divcam::daemon {

// The lens a frame was captured through, as far as the rails need it. `generation`
// changes whenever the node installs a new lens.
struct RailLens {
  std::uint64_t generation = 0;
  double alpha = 0.0;
  model::Vec2 center_px = model::Vec2::Zero();
};

// What /status, STATUS= and the summary show of a measurement: scalars only, so that
// handing it over allocates nothing.
struct RailSummary {
  bool ok = false;
  std::uint32_t flags = 0;  // rails::Flag bits
  double distance_m = 0.0;
  double sigma_m = 0.0;
  std::optional<double> filtered_distance_m;
  double best_distance_m() const { return filtered_distance_m.value_or(distance_m); }
};

struct RailReading {
  std::uint64_t count = 0;            // measurements finished so far; 0: none yet
  std::uint64_t source_sequence = 0;  // the frame this one was measured on
  divcam_shm_measurement shm{};
  // The rails' scene-plane lines (Rail::line, normalised undistorted coordinates of Eq. 3),
  // shm.rails_valid of them: what the stream's overlay draws.
  std::array<model::Vec3, DIVCAM_SHM_RAIL_COUNT> lines{};
  RailSummary summary;
};

class RailStage {
 public:
  // Frames of `width` x `height`. `synchronous` measures every frame on the caller's
  // thread (lossless sources).
  RailStage(int width, int height, const RailsConfig& config, bool synchronous, Metrics& metrics);
  ~RailStage();
  RailStage(const RailStage&) = delete;
  RailStage& operator=(const RailStage&) = delete;

  // Whether offer() would take a frame captured at `timestamp_ns` (the rate limit and,
  // when asynchronous, a free place): the caller can skip making the grey image.
  bool wants(std::int64_t timestamp_ns) const;
  // The distorted 8-bit grey frame, copied when asynchronous.
  void offer(const cv::Mat& grey, std::uint64_t source_sequence, std::int64_t timestamp_ns, const RailLens& lens);
  // The newest finished measurement. Throws divcam::Error when the measuring thread failed.
  RailReading latest() const;

 private:
  struct Job {
    std::uint64_t source_sequence = 0;
    RailLens lens;
  };
  void measure(const cv::Mat& grey, const Job& job);  // on the measuring thread only
  void run();

  const int width_, height_;
  const RailsConfig config_;
  const bool synchronous_;
  Metrics& metrics_;

  // The measuring thread's own state.
  std::unique_ptr<rails::RailMeter> meter_;
  std::uint64_t meter_generation_ = 0;
  rails::Measurement measured_;  // reused: no allocation on a tracked frame
  cv::Mat working_;

  mutable std::mutex mutex_;
  std::condition_variable pending_changed_;
  cv::Mat pending_;  // the next frame to measure, when has_pending_
  Job pending_job_;
  bool has_pending_ = false;
  bool stop_ = false;
  std::optional<std::int64_t> last_offer_ns_;  // of the last frame taken
  RailReading latest_;
  std::optional<std::string> failure_;
  std::thread thread_;  // asynchronous only
};

}  // namespace divcam::daemon
