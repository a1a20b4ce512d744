// The daemon's side of systemd's notify protocol (sd_notify(3)) over $NOTIFY_SOCKET:
// READY=1, RELOADING=1, STOPPING=1, STATUS=..., WATCHDOG=1. Outside systemd (no
// $NOTIFY_SOCKET) every call is a no-op.
#pragma once

#include <chrono>
#include <string_view>

namespace divcam::daemon {

class ServiceNotifier {
 public:
  ServiceNotifier();

  void ready() const;
  void reloading() const;
  void stopping() const;
  void status(std::string_view text) const;  // no allocation: called while frames flow
  void watchdog() const;

  // The interval systemd expects WATCHDOG=1 within ($WATCHDOG_USEC), zero when the
  // watchdog is off. The daemon pings at half of it.
  std::chrono::microseconds watchdog_interval() const { return watchdog_interval_; }

 private:
  void send(const char* message) const;
  std::chrono::microseconds watchdog_interval_{0};
};

}  // namespace divcam::daemon
