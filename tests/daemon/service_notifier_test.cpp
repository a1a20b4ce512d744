// The notify protocol on the wire: the test binds $NOTIFY_SOCKET itself, as systemd does.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include "divcam/daemon/service_notifier.hpp"
#include "notify_socket.hpp"

namespace divcam::daemon {
namespace {

TEST(ServiceNotifier, SendsEachMessageToNotifySocket) {
  NotifySocket socket;
  const ServiceNotifier notifier;
  notifier.ready();
  EXPECT_EQ(socket.receive(), "READY=1");
  notifier.status("fps=30.0 alpha=-0.2500");
  EXPECT_EQ(socket.receive(), "STATUS=fps=30.0 alpha=-0.2500");
  notifier.watchdog();
  EXPECT_EQ(socket.receive(), "WATCHDOG=1");
  notifier.reloading();
  EXPECT_EQ(socket.receive(), "RELOADING=1");
  notifier.stopping();
  EXPECT_EQ(socket.receive(), "STOPPING=1");
}

TEST(ServiceNotifier, ReadsTheWatchdogIntervalForThisProcess) {
  setenv("WATCHDOG_USEC", "4000000", 1);
  setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
  EXPECT_EQ(ServiceNotifier().watchdog_interval().count(), 4000000);
  setenv("WATCHDOG_PID", std::to_string(getpid() + 1).c_str(), 1);  // meant for another process
  EXPECT_EQ(ServiceNotifier().watchdog_interval().count(), 0);
  unsetenv("WATCHDOG_USEC");
  unsetenv("WATCHDOG_PID");
}

TEST(ServiceNotifier, IsANoOpOutsideSystemd) {
  unsetenv("NOTIFY_SOCKET");
  const ServiceNotifier notifier;
  EXPECT_NO_FATAL_FAILURE(notifier.ready());
  EXPECT_EQ(notifier.watchdog_interval().count(), 0);
}

}  // namespace
}  // namespace divcam::daemon
