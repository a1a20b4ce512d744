// The camera node: the pipeline divcamd runs.
//
//   capture thread:    FrameSource::read -> FrameQueue (bounded; when full the oldest
//                      frame is dropped and counted)
//   processing thread: [calibrate from the board while no lens is known]
//                      -> undistort with the current LUT straight into a shared-memory slot
//                      -> offer the *distorted* frame to the RailStage (Eq. 28), which
//                         measures on a thread of its own ("divcam-rails"), or in line for
//                         lossless sources
//                      -> commit the slot with the newest measurement
//   caller's thread:   the service loop (src/daemon/service_loop.hpp): signals
//                      (SIGTERM/SIGINT stop, SIGHUP reload), sd_notify READY / WATCHDOG /
//                      STATUS
//   HTTP thread:       the endpoints (HttpEndpoint)
//
// A new lens (reload, calibration) builds its LUT off the hot path and is swapped in as
// one immutable LensState between two frames, so no frame is undistorted with half of
// each; a frame of another size has the processing thread rebuild the lens, the segment
// and the rails stage for it. A frame that fails is dropped and counted
// (DropReason::processing_error); only source.fail_after_s of failing frames stop the node.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "divcam/daemon/config.hpp"
#include "divcam/daemon/metrics.hpp"

namespace divcam::daemon {

// Why the node stopped.
enum class StopCause {
  source_ended,       // a finite source (a replay without loop) ended
  max_frames,         // source.max_frames reached
  signal,             // SIGTERM or SIGINT
  capture_failed,     // the source threw
  processing_failed,  // every frame failed for source.fail_after_s
};

// divcamd's exit code for a cause: 1 when the node stopped because it could not go on
// (capture_failed, processing_failed), so that systemd restarts it; else 0.
int exit_code(StopCause cause);

struct NodeSummary {
  std::uint64_t frames_captured = 0;
  std::uint64_t frames_published = 0;
  std::uint64_t rail_measurements = 0;
  std::uint64_t measurements_ok = 0;
  std::vector<std::pair<std::string, std::uint64_t>> drops;  // by reason
  std::optional<double> alpha;
  std::optional<double> alpha_sigma;
  std::optional<double> track_distance_m;  // the filtered distance at the end
  std::optional<double> sigma_m;
  std::optional<double> truth_alpha;  // from a synthetic source's metadata
  std::optional<double> truth_track_distance_m;
  StopCause stop_cause = StopCause::signal;
  std::string stop_reason;  // for people: "the source ended", "SIGTERM", "processing failed: ..."
  // One line per item, for people.
  std::string text() const;
};

class Node {
 public:
  explicit Node(Config config, std::string config_path = "");
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  // Runs until SIGTERM/SIGINT, the end of a finite source, or source.max_frames. The
  // calling thread must have SIGTERM, SIGINT and SIGHUP blocked (block_signals()) before
  // any thread is started, so that they arrive here. Throws divcam::Error when the node
  // cannot start (source, calibration file, shared memory, HTTP port).
  NodeSummary run();

  const Metrics& metrics() const { return metrics_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Metrics metrics_;
};

// Blocks the signals Node::run() waits for, in the calling thread and every thread it
// starts later.
void block_signals();

}  // namespace divcam::daemon
