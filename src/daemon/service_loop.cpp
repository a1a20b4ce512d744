#include "service_loop.hpp"

#include <signal.h>

#include <chrono>

#include "divcam/daemon/node.hpp"

namespace divcam::daemon {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

sigset_t node_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGHUP);
  return set;
}

}  // namespace

void block_signals() {
  const sigset_t set = node_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

int ServiceLoop::run(const std::function<bool()>& finished, const std::function<void()>& reload) {
  const sigset_t set = node_signals();
  const timespec tick{0, 100'000'000};
  bool ready = false;
  const auto watchdog_every = notifier_.watchdog_interval() / 2;
  auto last_watchdog = Clock::now();
  std::uint64_t watchdog_progress = 0;
  auto last_status = Clock::now();
  std::uint64_t status_published = 0;

  while (!finished()) {
    const int signal = sigtimedwait(&set, nullptr, &tick);
    if (signal == SIGTERM || signal == SIGINT) {
      notifier_.stopping();
      return signal;
    }
    if (signal == SIGHUP) {
      notifier_.reloading();
      reload();
      if (ready) notifier_.ready();  // before the first frame, READY=1 waits for it
    }

    const auto now = Clock::now();
    if (!ready && metrics_.frames_published > 0) {
      notifier_.ready();  // only once the first frame is out
      ready = true;
    }
    // A stalled camera or a hung stage stops the pings and systemd restarts the service.
    if (watchdog_every.count() > 0 && now - last_watchdog >= watchdog_every) {
      if (metrics_.frames_processed > watchdog_progress) notifier_.watchdog();
      watchdog_progress = metrics_.frames_processed;
      last_watchdog = now;
    }
    if (now - last_status >= 1s) {
      const double seconds = std::chrono::duration<double>(now - last_status).count();
      const std::uint64_t published = metrics_.frames_published;
      metrics_.fps = static_cast<double>(published - status_published) / seconds;
      status_published = published;
      last_status = now;
      char status[256];
      status_.line(status);
      notifier_.status(status);
    }
  }
  return 0;
}

}  // namespace divcam::daemon
