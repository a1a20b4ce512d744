// The node's shared-memory side: the producer of its segment (made again for frames of
// another size) and /snapshot.jpg, which the HTTP thread asks for and the processing
// thread fills from the next frame it writes. No frame is copied or encoded while nobody
// asks.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "divcam/daemon/config.hpp"
#include "divcam/image/pixel_format.hpp"
#include "divcam/shm/producer.hpp"

namespace divcam::daemon {

class Publisher {
 public:
  // Frames in `format` (the [undistort] format) to the segment of `config`.
  Publisher(const PublishConfig& config, image::PixelFormat format);

  // Creates the segment for frames of this size, replacing the node's own one.
  void open(int width, int height);
  // open() unless the segment is open for frames of this size.
  void open_for(int width, int height);
  bool is_open() const { return producer_.has_value(); }

  // Records that the node is alive while no frame is published; nothing before open().
  void heartbeat();
  // The next slot to write a frame into (open() first).
  shm::SlotWriter begin_frame() { return producer_->begin_frame(); }
  // Encodes the frame written into `slot` when a snapshot is wanted.
  void offer_snapshot(const shm::SlotWriter& slot);
  void commit_frame(const shm::FrameMeta& meta, const shm::Measurement& measurement) {
    producer_->commit_frame(meta, measurement);
  }

  // The HTTP thread: the JPEG of the next frame published, or nothing after 2 s.
  std::vector<std::uint8_t> snapshot();

 private:
  const PublishConfig& config_;
  image::PixelFormat format_;
  std::optional<shm::Producer> producer_;

  std::mutex snapshot_mutex_;
  std::condition_variable snapshot_ready_;
  bool snapshot_wanted_ = false;
  std::vector<std::uint8_t> snapshot_jpeg_;
};

}  // namespace divcam::daemon
