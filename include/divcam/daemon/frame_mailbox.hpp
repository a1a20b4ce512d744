// The hand-off between the capture thread and the processing thread: a freshest-frame
// mailbox of three reused frames (capture fills one, one waits, processing works on one).
// A frame that is still waiting when a newer one arrives is replaced and counted as a
// drop: a slow stage never makes the camera queue up stale frames, and nothing is
// allocated per frame once the frames have reached their size.
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>

#include "divcam/image/frame.hpp"

namespace divcam::daemon {

class FrameMailbox {
 public:
  // Capture side: the frame to fill next.
  image::Frame& back() { return back_; }
  // Offers back() as the freshest frame. Returns true when it replaced a frame that
  // processing had not taken (that frame is dropped).
  bool post();
  // Lossless hand-off (replays): waits until processing has taken the previous frame (or
  // the mailbox is closed), then offers back(). Never drops.
  void post_when_free();

  // Processing side: waits up to `timeout` for a frame; true when front() holds a new one.
  // Returns false at once after close() when nothing is waiting.
  bool take(std::chrono::milliseconds timeout);
  image::Frame& front() { return front_; }

  // No more frames will come (the source ended or the node stops).
  void close();
  bool closed() const;

 private:
  mutable std::mutex mutex_;
  std::condition_variable ready_;  // a frame is pending
  std::condition_variable taken_;  // the pending frame was taken
  image::Frame back_, pending_, front_;
  bool has_pending_ = false;
  bool closed_ = false;
};

}  // namespace divcam::daemon
