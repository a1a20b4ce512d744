// What the node says about itself: the /status JSON (HTTP thread), the STATUS= line
// (caller's thread) and the summary when it stops, from the metrics (the frame rate
// among them), the lens, the calibration's progress and the newest rail measurement,
// which the processing thread hands in here.
#pragma once

#include <cstdint>
#include <mutex>
#include <optional>
#include <string>

#include "divcam/capture/frame_source.hpp"
#include "divcam/daemon/metrics.hpp"
#include "divcam/daemon/node.hpp"
#include "divcam/daemon/rail_stage.hpp"
#include "lens_keeper.hpp"

namespace divcam::daemon {

class NodeStatus {
 public:
  NodeStatus(const std::string& shm_name, const Metrics& metrics, const LensKeeper& lenses)
      : shm_name_(shm_name), metrics_(metrics), lenses_(lenses) {}

  void set_source(const capture::SourceInfo& info) { info_ = info; }  // before the HTTP thread starts
  // The newest finished rail measurement (the processing thread).
  void set_latest(const RailSummary& summary);
  RailSummary latest() const;

  std::string json() const;
  // /healthz: why the node is unwell (no frame published for three frame periods, and at
  // least 2 s), or nothing. `now_ns` and the metrics' last frame on CLOCK_MONOTONIC.
  std::optional<std::string> unwell(std::int64_t now_ns) const;
  // STATUS=, written into `text` (no allocation).
  void line(char (&text)[256]) const;
  // The summary divcamd prints when it stops, but for why it stopped (the node's).
  NodeSummary summary() const;

 private:
  const std::string& shm_name_;
  const Metrics& metrics_;
  const LensKeeper& lenses_;
  capture::SourceInfo info_;
  mutable std::mutex mutex_;  // guards latest_
  RailSummary latest_;
};

}  // namespace divcam::daemon
