#include "replay/replay_source.hpp"

#include <algorithm>
#include <thread>
#include <utility>

#include "divcam/core/error.hpp"

namespace divcam::capture {

ReplaySource::ReplaySource(std::string uri, const SourceOptions& options) : options_(options) {
  info_.uri = std::move(uri);
  info_.backend = "replay";
}

void ReplaySource::prime() {
  if (!fetch()) throw Error(info_.uri + " holds no frame that divcam can read");
  info_.format = pending_.format();
  info_.width = pending_.width();
  info_.height = pending_.height();
}

bool ReplaySource::fetch() {
  if (ended_) return false;
  if (options_.max_frames != 0 && stats_.frames >= options_.max_frames) {
    ended_ = true;
    return false;
  }
  for (;;) {
    if (next_frame(pending_)) {
      const image::FrameInfo recorded = pending_.info;
      if (!first_in_pass_) first_in_pass_ = recorded;
      if (last_in_pass_ && recorded.sequence > last_in_pass_->sequence + 1)
        stats_.sequence_gaps += recorded.sequence - last_in_pass_->sequence - 1;
      last_in_pass_ = recorded;
      ++frames_in_pass_;
      pending_.info.timestamp_ns += loop_time_offset_;
      pending_.info.sequence += loop_sequence_offset_;
      has_pending_ = true;
      return true;
    }
    if (!options_.loop || frames_in_pass_ == 0) break;
    // The next pass continues one frame period after this one, so that timestamps and
    // sequence numbers keep increasing as they would on a camera.
    const std::int64_t span = last_in_pass_->timestamp_ns - first_in_pass_->timestamp_ns;
    const double fps = info_.fps > 0 ? info_.fps : kImageSequenceFps;
    const std::int64_t period = frames_in_pass_ > 1 ? span / static_cast<std::int64_t>(frames_in_pass_ - 1)
                                                    : static_cast<std::int64_t>(1e9 / fps);
    loop_time_offset_ += span + std::max<std::int64_t>(period, 1);
    loop_sequence_offset_ += last_in_pass_->sequence - first_in_pass_->sequence + 1;
    first_in_pass_.reset();
    last_in_pass_.reset();
    frames_in_pass_ = 0;
    rewind();
  }
  ended_ = true;
  return false;
}

std::chrono::steady_clock::time_point ReplaySource::due_time(std::int64_t timestamp_ns) {
  if (!pace_start_) {
    pace_start_ = std::chrono::steady_clock::now();
    pace_origin_ns_ = timestamp_ns;
  }
  return *pace_start_ + std::chrono::nanoseconds(timestamp_ns - pace_origin_ns_);
}

ReadStatus ReplaySource::read(image::Frame& out, std::chrono::milliseconds timeout) {
  if (!has_pending_ && !fetch()) return ReadStatus::end_of_stream;
  if (options_.real_time) {
    const auto due = due_time(pending_.info.timestamp_ns);
    if (due > std::chrono::steady_clock::now() + timeout) {
      std::this_thread::sleep_for(timeout);
      ++stats_.timeouts;
      return ReadStatus::timeout;
    }
    std::this_thread::sleep_until(due);
  }
  // Swapping hands the consumer the filled buffer and keeps its old one for the next
  // frame: no allocation per frame once both have grown to the frame size.
  std::swap(out, pending_);
  has_pending_ = false;
  ++stats_.frames;
  return ReadStatus::frame;
}

}  // namespace divcam::capture
