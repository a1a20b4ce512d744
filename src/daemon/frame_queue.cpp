#include "divcam/daemon/frame_queue.hpp"

#include <utility>

#include "divcam/core/error.hpp"

namespace divcam::daemon {

FrameQueue::FrameQueue(std::size_t depth) : ring_(depth) {
  if (depth == 0) throw Error("a frame queue needs a depth of at least 1");
}

void FrameQueue::push_locked() {
  std::swap(back_, ring_[(head_ + count_) % ring_.size()]);
  ++count_;
}

bool FrameQueue::post() {
  bool dropped = false;
  {
    std::lock_guard lock(mutex_);
    if (count_ == ring_.size()) {  // the oldest frame goes; its buffer is refilled later
      head_ = (head_ + 1) % ring_.size();
      --count_;
      dropped = true;
    }
    push_locked();
  }
  ready_.notify_one();
  return dropped;
}

void FrameQueue::post_when_free() {
  {
    std::unique_lock lock(mutex_);
    taken_.wait(lock, [&] { return count_ < ring_.size() || closed_; });
    if (closed_) return;
    push_locked();
  }
  ready_.notify_one();
}

bool FrameQueue::take(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (!ready_.wait_for(lock, timeout, [&] { return count_ > 0 || closed_; })) return false;
  if (count_ == 0) return false;
  std::swap(front_, ring_[head_]);
  head_ = (head_ + 1) % ring_.size();
  --count_;
  taken_.notify_one();
  return true;
}

void FrameQueue::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  ready_.notify_all();
  taken_.notify_all();
}

bool FrameQueue::closed() const {
  std::lock_guard lock(mutex_);
  return closed_ && count_ == 0;
}

}  // namespace divcam::daemon
