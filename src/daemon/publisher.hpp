// The node's shared-memory side: the producer of its segment (made again for frames of
// another size), and the JPEGs of /snapshot.jpg and /stream, which the HTTP thread asks
// for and the processing thread encodes from the next frame it writes. No frame is
// converted or encoded while nobody asks.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "divcam/daemon/config.hpp"
#include "divcam/daemon/rail_stage.hpp"
#include "divcam/image/pixel_format.hpp"
#include "divcam/shm/producer.hpp"
#include "lens_keeper.hpp"

namespace divcam::daemon {

class Publisher {
 public:
  // Frames in `format` (the [undistort] format) to the segment of `config`; the stream's
  // JPEGs `stream_width` wide (0: as wide as the frames), with the rails drawn on them
  // when `stream_overlay` (HttpConfig).
  Publisher(const PublishConfig& config, image::PixelFormat format, int stream_width, bool stream_overlay);

  // Creates the segment for frames of this size, replacing the node's own one.
  void open(int width, int height);
  // open() unless the segment is open for frames of this size.
  void open_for(int width, int height);
  bool is_open() const { return producer_.has_value(); }

  // Records that the node is alive while no frame is published; nothing before open().
  void heartbeat();
  // The next slot to write a frame into (open() first).
  shm::SlotWriter begin_frame() { return producer_->begin_frame(); }
  // Encodes the frame written into `slot` for the snapshot and the stream, when wanted;
  // the stream's overlay shows `rails` in the frame's `geometry` (undistorted frames), or
  // nothing with rails == nullptr.
  void offer_frame(const shm::SlotWriter& slot, const divcam_shm_geometry& geometry, const RailReading* rails);
  void commit_frame(const shm::FrameMeta& meta, const shm::Measurement& measurement) {
    producer_->commit_frame(meta, measurement);
  }

  // The HTTP thread: the JPEG of the next frame published, or nothing after 2 s.
  std::vector<std::uint8_t> snapshot() { return next_jpeg(snapshot_); }
  // The same, `stream_width` wide.
  std::vector<std::uint8_t> stream_frame() { return next_jpeg(stream_); }

 private:
  struct JpegWanted {
    int width = 0;  // 0: the frame's
    bool wanted = false;
    std::vector<std::uint8_t> jpeg;
  };
  std::vector<std::uint8_t> next_jpeg(JpegWanted& request);

  const PublishConfig& config_;
  image::PixelFormat format_;
  bool stream_overlay_;
  std::optional<shm::Producer> producer_;

  std::mutex jpeg_mutex_;
  std::condition_variable jpeg_ready_;
  JpegWanted snapshot_, stream_;
};

}  // namespace divcam::daemon
