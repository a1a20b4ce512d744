#include "divcam/daemon/rail_stage.hpp"

#include <pthread.h>

#include <algorithm>
#include <chrono>

#include "divcam/core/error.hpp"
#include "divcam/model/normalization.hpp"

namespace divcam::daemon {
namespace {

divcam_shm_measurement to_shm(const rails::Measurement& m) {
  divcam_shm_measurement out{};
  if (m.ok) {
    out.flags |= DIVCAM_SHM_MEAS_DISTANCE_VALID;
    out.distance_m = m.distance_m;
    out.sigma_m = m.sigma_m;
  }
  const std::size_t n = std::min<std::size_t>(m.rails.size(), DIVCAM_SHM_RAIL_COUNT);
  out.rails_valid = static_cast<std::uint32_t>(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) out.rails[i][k] = m.rails[i].center[k];
  return out;
}

}  // namespace

RailStage::RailStage(int width, int height, const RailsConfig& config, bool synchronous, Metrics& metrics)
    : width_(width), height_(height), config_(config), synchronous_(synchronous), metrics_(metrics) {
  if (!synchronous_) {
    pending_.create(height, width, CV_8UC1);  // sized once: offers copy without allocating
    working_.create(height, width, CV_8UC1);
    thread_ = std::thread([this] { run(); });
  }
}

RailStage::~RailStage() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  pending_changed_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool RailStage::wants(std::int64_t timestamp_ns) const {
  std::lock_guard lock(mutex_);
  // 95% of the interval: a rate that divides the frame rate (15 Hz of 60 fps) must not
  // lose every other measurement to a frame timestamp a hair early. Time that runs back
  // (a replay starting over) starts the count again.
  if (config_.max_rate_hz > 0 && last_offer_ns_) {
    const std::int64_t elapsed = timestamp_ns - *last_offer_ns_;
    if (elapsed >= 0 && static_cast<double>(elapsed) < 0.95e9 / config_.max_rate_hz) return false;
  }
  return synchronous_ || !has_pending_;
}

void RailStage::offer(const cv::Mat& grey, std::uint64_t source_sequence, std::int64_t timestamp_ns,
                      const RailLens& lens) {
  if (!wants(timestamp_ns)) return;
  const Job job{source_sequence, lens};
  {
    std::lock_guard lock(mutex_);
    last_offer_ns_ = timestamp_ns;
    if (!synchronous_) {
      grey.copyTo(pending_);
      pending_job_ = job;
      has_pending_ = true;
    }
  }
  if (synchronous_) {
    measure(grey, job);
  } else {
    pending_changed_.notify_one();
  }
}

RailReading RailStage::latest() const {
  std::lock_guard lock(mutex_);
  if (failure_) throw Error("rail measurement: " + *failure_);
  return latest_;
}

void RailStage::measure(const cv::Mat& grey, const Job& job) {
  // A new lens needs a new meter: tracked rails and the filter belong to the old alpha.
  if (!meter_ || meter_generation_ != job.lens.generation) {
    meter_ = std::make_unique<rails::RailMeter>(model::Normalization(width_, height_, job.lens.center_px),
                                                job.lens.alpha, config_.meter);
    meter_generation_ = job.lens.generation;
  }
  const auto t0 = std::chrono::steady_clock::now();
  meter_->measure(grey, measured_);
  metrics_.measure.observe(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  const rails::Measurement& m = measured_;
  metrics_.rail_measurements++;
  const RailSummary summary{m.ok, m.flags, m.distance_m, m.sigma_m, m.filtered_distance_m};
  if (m.ok) {
    metrics_.measurements_ok++;
    metrics_.track_distance_m = summary.best_distance_m();
    metrics_.track_distance_sigma_m = m.sigma_m;
  }
  std::lock_guard lock(mutex_);
  latest_.count++;
  latest_.source_sequence = job.source_sequence;
  latest_.shm = to_shm(m);
  for (std::size_t i = 0; i < latest_.shm.rails_valid; ++i) latest_.lines[i] = m.rails[i].line;
  latest_.summary = summary;
}

void RailStage::run() {
  pthread_setname_np(pthread_self(), "divcam-rails");
  for (;;) {
    Job job;
    {
      std::unique_lock lock(mutex_);
      pending_changed_.wait(lock, [&] { return has_pending_ || stop_; });
      if (stop_) return;
      cv::swap(pending_, working_);
      job = pending_job_;
      has_pending_ = false;
    }
    try {
      measure(working_, job);
    } catch (const std::exception& e) {  // reported to the processing thread by latest()
      std::lock_guard lock(mutex_);
      failure_ = e.what();
      return;
    }
  }
}

}  // namespace divcam::daemon
