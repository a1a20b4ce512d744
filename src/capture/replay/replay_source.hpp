// Replay sources: recorded MCAP files, videos, single images and image sequences played
// back through the FrameSource interface, so that everything after the source runs on
// recordings exactly as on a live camera.
//
// ReplaySource holds what they share: pacing by the frames' timestamps (real time) or
// as fast as the consumer reads, looping with timestamps and sequence numbers that keep
// increasing across passes, the frame limit, and the counters.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "divcam/capture/frame_source.hpp"

namespace divcam::capture {

class ReplaySource : public FrameSource {
 public:
  SourceInfo info() const override { return info_; }
  ReadStatus read(image::Frame& out, std::chrono::milliseconds timeout) override;
  SourceStats stats() const override { return stats_; }

 protected:
  ReplaySource(std::string uri, const SourceOptions& options);
  // Reads the first frame, so that info() knows format and size before the first
  // read(); throws divcam::Error when the input holds no frame at all.
  void prime();

  // The next frame of the input with its timestamp and sequence number; false at the
  // end of the input.
  virtual bool next_frame(image::Frame& out) = 0;
  // Back to the first frame, for looping.
  virtual void rewind() = 0;
  // The caller's count of frames it dropped as corrupt (a damaged recording).
  void count_corrupt() { ++stats_.corrupt; }
  void set_fps(double fps) { info_.fps = fps; }
  void set_metadata(std::map<std::string, std::string> metadata) { info_.metadata = std::move(metadata); }

 private:
  bool fetch();  // next frame of the stream (looping) into pending_
  std::chrono::steady_clock::time_point due_time(std::int64_t timestamp_ns);

  SourceInfo info_;
  SourceOptions options_;
  SourceStats stats_;
  image::Frame pending_;
  bool has_pending_ = false;
  bool ended_ = false;
  // Looping: what a pass adds to timestamps and sequence numbers.
  std::int64_t loop_time_offset_ = 0;
  std::uint64_t loop_sequence_offset_ = 0;
  std::uint64_t frames_in_pass_ = 0;
  std::optional<image::FrameInfo> first_in_pass_;
  std::optional<image::FrameInfo> last_in_pass_;
  std::optional<image::FrameInfo> last_delivered_;
  // Real-time pacing: the wall-clock time that corresponds to `pace_origin_ns_`.
  std::optional<std::chrono::steady_clock::time_point> pace_start_;
  std::int64_t pace_origin_ns_ = 0;
};

// Image sequences and single images have no timestamps; they are replayed as a camera
// at this rate.
inline constexpr double kImageSequenceFps = 30.0;

// MCAP recordings (record::RecordingReader). Damage is logged as a warning, counted in
// stats().corrupt, and the intact frames are replayed.
std::unique_ptr<FrameSource> open_mcap_replay(const std::string& path, const SourceOptions& options);
// Anything cv::VideoCapture opens; frames are BGR24, timestamps from the frame rate.
std::unique_ptr<FrameSource> open_video_replay(const std::string& path, const SourceOptions& options);
// Images in this order (GREY or BGR24 as stored), each one frame. 16-bit images are
// scaled to 8 bits by the depth of their data: full 16 bits, or 12 bits when no sample
// exceeds 4095 (12-bit data in the low bits, as machine-vision drivers write it).
std::unique_ptr<FrameSource> open_image_replay(const std::string& uri, std::vector<std::string> paths,
                                               const SourceOptions& options);

// The images a glob pattern ("frames/*.png") or a directory holds, sorted by name;
// throws divcam::Error when there is none.
std::vector<std::string> list_images(const std::string& pattern_or_directory);

}  // namespace divcam::capture
