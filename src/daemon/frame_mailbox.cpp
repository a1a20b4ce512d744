#include "divcam/daemon/frame_mailbox.hpp"

#include <utility>

namespace divcam::daemon {

bool FrameMailbox::post() {
  bool replaced;
  {
    std::lock_guard lock(mutex_);
    std::swap(back_, pending_);
    replaced = has_pending_;
    has_pending_ = true;
  }
  ready_.notify_one();
  return replaced;
}

void FrameMailbox::post_when_free() {
  {
    std::unique_lock lock(mutex_);
    taken_.wait(lock, [&] { return !has_pending_ || closed_; });
    if (closed_) return;
    std::swap(back_, pending_);
    has_pending_ = true;
  }
  ready_.notify_one();
}

bool FrameMailbox::take(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (!ready_.wait_for(lock, timeout, [&] { return has_pending_ || closed_; })) return false;
  if (!has_pending_) return false;
  std::swap(front_, pending_);
  has_pending_ = false;
  taken_.notify_one();
  return true;
}

void FrameMailbox::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  ready_.notify_all();
  taken_.notify_all();
}

bool FrameMailbox::closed() const {
  std::lock_guard lock(mutex_);
  return closed_ && !has_pending_;
}

}  // namespace divcam::daemon
