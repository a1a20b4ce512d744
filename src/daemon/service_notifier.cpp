#include "divcam/daemon/service_notifier.hpp"

#include <systemd/sd-daemon.h>

#include <cstdint>

namespace divcam::daemon {

ServiceNotifier::ServiceNotifier() {
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0) watchdog_interval_ = std::chrono::microseconds(usec);
}

void ServiceNotifier::send(const std::string& message) const {
  // A failed notification must not stop the camera; systemd's own timeouts handle it.
  (void)sd_notify(0, message.c_str());
}

void ServiceNotifier::ready() const { send("READY=1"); }
void ServiceNotifier::reloading() const { send("RELOADING=1"); }
void ServiceNotifier::stopping() const { send("STOPPING=1"); }
void ServiceNotifier::watchdog() const { send("WATCHDOG=1"); }
void ServiceNotifier::status(const std::string& text) const { send("STATUS=" + text); }

}  // namespace divcam::daemon
