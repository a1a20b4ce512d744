#include "divcam/daemon/service_notifier.hpp"

#include <systemd/sd-daemon.h>

#include <cstdint>
#include <cstdio>

namespace divcam::daemon {

ServiceNotifier::ServiceNotifier() {
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0) watchdog_interval_ = std::chrono::microseconds(usec);
}

void ServiceNotifier::send(const char* message) const {
  // A failed notification must not stop the camera; systemd's own timeouts handle it.
  (void)sd_notify(0, message);
}

void ServiceNotifier::ready() const { send("READY=1"); }
void ServiceNotifier::reloading() const { send("RELOADING=1"); }
void ServiceNotifier::stopping() const { send("STOPPING=1"); }
void ServiceNotifier::watchdog() const { send("WATCHDOG=1"); }
void ServiceNotifier::status(std::string_view text) const {
  char message[512];
  std::snprintf(message, sizeof message, "STATUS=%.*s", static_cast<int>(text.size()), text.data());
  send(message);
}

}  // namespace divcam::daemon
