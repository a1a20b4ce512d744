// The caller's thread of a running node: it waits for signals (SIGTERM and SIGINT stop,
// SIGHUP reloads) and speaks systemd's notify protocol: READY=1 once the first frame is
// published, WATCHDOG=1 only while frames move through the pipeline, STATUS= and the
// frame rate (Metrics::fps) once a second.
#pragma once

#include <functional>

#include "divcam/daemon/metrics.hpp"
#include "divcam/daemon/service_notifier.hpp"
#include "node_status.hpp"

namespace divcam::daemon {

class ServiceLoop {
 public:
  // Reads systemd's $NOTIFY_SOCKET and $WATCHDOG_USEC (ServiceNotifier).
  ServiceLoop(Metrics& metrics, const NodeStatus& status) : metrics_(metrics), status_(status) {}

  // Runs until `finished()` (the pipeline ended by itself: 0) or SIGTERM/SIGINT (that
  // signal, after STOPPING=1). On SIGHUP it calls `reload()` between RELOADING=1 and
  // READY=1. The signals must be blocked in every thread (block_signals()).
  int run(const std::function<bool()>& finished, const std::function<void()>& reload);

 private:
  Metrics& metrics_;
  const NodeStatus& status_;
  ServiceNotifier notifier_;
};

}  // namespace divcam::daemon
