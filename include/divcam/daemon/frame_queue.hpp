// The hand-off between the capture thread and the processing thread: a bounded FIFO of
// reused frames. When it is full, a newly captured frame pushes out the oldest waiting
// one, which is counted as a drop: a slow stage never makes the camera's frames go stale
// by more than `depth` frame intervals, and a short stall of the processing thread (the
// scheduler, a page fault, a neighbour on the host) is absorbed instead of costing frames.
// Frames are swapped, never copied, and their storage only grows, so nothing is allocated
// per frame once the depth + 2 frames have reached their size.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <vector>

#include "divcam/image/frame.hpp"

namespace divcam::daemon {

class FrameQueue {
 public:
  // `depth` >= 1 frames may wait between capture and processing.
  explicit FrameQueue(std::size_t depth);

  // Capture side: the frame to fill next.
  image::Frame& back() { return back_; }
  // Queues back(). Returns true when the queue was full and its oldest frame was dropped.
  bool post();
  // Lossless hand-off (replays): waits while the queue is full (or until close()), then
  // queues back(). Never drops.
  void post_when_free();

  // Processing side: waits up to `timeout` for a frame; true when front() holds the
  // oldest queued one. Returns false at once after close() when nothing is queued.
  bool take(std::chrono::milliseconds timeout);
  image::Frame& front() { return front_; }

  // No more frames will come (the source ended or the node stops).
  void close();
  bool closed() const;
  std::size_t depth() const { return ring_.size(); }

 private:
  void push_locked();  // needs a free place

  mutable std::mutex mutex_;
  std::condition_variable ready_;  // a frame is queued
  std::condition_variable taken_;  // a place became free
  image::Frame back_, front_;
  std::vector<image::Frame> ring_;  // queued frames: head_, head_ + 1, ... (count_ of them)
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  bool closed_ = false;
};

}  // namespace divcam::daemon
