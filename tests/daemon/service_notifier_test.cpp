// The notify protocol on the wire: the test binds $NOTIFY_SOCKET itself, as systemd does.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include "divcam/daemon/service_notifier.hpp"

namespace divcam::daemon {
namespace {

class NotifySocket {
 public:
  NotifySocket() {
    path_ = "/tmp/divcam-notify-" + std::to_string(getpid()) + ".sock";
    unlink(path_.c_str());
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    path_.copy(addr.sun_path, sizeof addr.sun_path - 1);
    EXPECT_EQ(bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    timeval timeout{2, 0};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    setenv("NOTIFY_SOCKET", path_.c_str(), 1);
  }
  ~NotifySocket() {
    unsetenv("NOTIFY_SOCKET");
    close(fd_);
    unlink(path_.c_str());
  }
  std::string receive() {
    char buffer[4096];
    const ssize_t n = recv(fd_, buffer, sizeof buffer, 0);
    return n > 0 ? std::string(buffer, static_cast<std::size_t>(n)) : std::string();
  }

 private:
  std::string path_;
  int fd_ = -1;
};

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
