#include "divcam/capture/shm_source.hpp"

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include <charconv>
#include <cstdint>
#include <thread>

#include "divcam/core/error.hpp"
#include "divcam/image/pixel_format.hpp"
#include "divcam/shm/consumer.hpp"

namespace divcam::capture {
namespace {

using Clock = std::chrono::steady_clock;

Error no_frame(const std::string& uri, std::chrono::seconds waited, const shm::Consumer& consumer) {
  return Error(uri + ": no frame for " + std::to_string(waited.count()) + " s; is divcamd running? (its producer, pid " +
               std::to_string(consumer.header().producer_pid) +
               (consumer.producer_alive() ? ", is running but publishes nothing)" : ", has exited)"));
}

class ShmSource final : public FrameSource {
 public:
  ShmSource(std::string uri, std::chrono::seconds wait, shm::Consumer consumer, shm::ReceivedFrame first,
            std::uint64_t max_frames)
      : uri_(std::move(uri)),
        wait_(wait),
        consumer_(std::move(consumer)),
        frame_(std::move(first)),
        max_frames_(max_frames) {
    const image::FrameView view = frame_.view();
    const divcam_shm_frame& f = frame_.frame;
    const divcam_shm_geometry& g = f.geometry;
    info_.uri = uri_;
    info_.backend = "shm";
    info_.format = view.format;
    info_.width = view.width;
    info_.height = view.height;
    // divcamd publishes its undistorted output; the lens it was undistorted with and where
    // its pixels are in the lens's coordinates are the first frame's (a reload of the
    // daemon can change them for later frames).
    info_.metadata = {{"shm.name", consumer_.name()},
                      {"shm.epoch", std::to_string(frame_.epoch)},
                      {"shm.producer_pid", std::to_string(consumer_.header().producer_pid)},
                      {"frames.undistorted", "true"},
                      {"frames.alpha", fmt::to_string(f.alpha)},
                      {"frames.geometry.scale", fmt::to_string(g.scale)},
                      {"frames.geometry.pixels_per_unit", fmt::to_string(g.pixels_per_unit)},
                      {"frames.geometry.principal_x", fmt::to_string(g.principal_x)},
                      {"frames.geometry.principal_y", fmt::to_string(g.principal_y)},
                      {"frames.geometry.focal_c", fmt::to_string(g.focal_c)},
                      {"frames.geometry.source_width", std::to_string(g.source_width)},
                      {"frames.geometry.source_height", std::to_string(g.source_height)}};
  }

  SourceInfo info() const override { return info_; }
  SourceStats stats() const override { return stats_; }

  ReadStatus read(image::Frame& out, std::chrono::milliseconds timeout) override {
    if (max_frames_ != 0 && stats_.frames >= max_frames_) return ReadStatus::end_of_stream;
    if (!pending_ && !consumer_.next(frame_, timeout)) {
      ++stats_.timeouts;
      if (Clock::now() - last_frame_time_ >= wait_ && !consumer_.producer_alive()) throw no_frame(uri_, wait_, consumer_);
      return ReadStatus::timeout;
    }
    pending_ = false;
    last_frame_time_ = Clock::now();
    if (frame_.reattached) {
      // A new producer's sequences start at 1 again: carry on after the last delivered.
      sequence_base_ = last_sequence_;
      ++stats_.reconnects;
      spdlog::warn("{}: a new producer (pid {}, epoch {}) replaced the segment", uri_,
                   consumer_.header().producer_pid, frame_.epoch);
    }
    const image::FrameView view = frame_.view();
    out.assign(view.format, view.width, view.height, view.stride, view.data);
    out.info.timestamp_ns = frame_.frame.capture_ns;
    out.info.sequence = last_sequence_ = sequence_base_ + frame_.frame.sequence;
    stats_.sequence_gaps += frame_.missed;
    ++stats_.frames;
    return ReadStatus::frame;
  }

 private:
  std::string uri_;
  std::chrono::seconds wait_;
  shm::Consumer consumer_;
  shm::ReceivedFrame frame_;
  bool pending_ = true;  // frame_ holds the first frame, read at opening
  std::uint64_t max_frames_;
  SourceInfo info_;
  SourceStats stats_;
  Clock::time_point last_frame_time_ = Clock::now();
  std::uint64_t sequence_base_ = 0;
  std::uint64_t last_sequence_ = 0;
};

}  // namespace

ShmUri parse_shm_uri(const std::string& uri) {
  const SourceUri split = split_source_uri(uri);
  if (split.scheme != "shm:") throw Error("'" + uri + "' does not start with shm:");
  const auto query = split.rest.find('?');
  ShmUri parts;
  parts.name = std::string(split.rest.substr(0, query));
  if (parts.name.empty())
    throw Error("'" + uri + "': no segment name; expected shm:NAME (the daemon's publish.shm_name)");
  if (query == std::string_view::npos) return parts;
  std::string_view options = split.rest.substr(query + 1);
  bool has_uid = false, has_wait = false;
  while (true) {
    const auto amp = options.find('&');
    const std::string_view option = options.substr(0, amp);
    const auto equals = option.find('=');
    const std::string_view key = option.substr(0, equals);
    const std::string_view value = equals == std::string_view::npos ? std::string_view{} : option.substr(equals + 1);
    // Whether the whole value is a number, read into `out`.
    const auto number = [&]<typename T>(T& out) {
      const auto [last, ec] = std::from_chars(value.data(), value.data() + value.size(), out);
      return !value.empty() && ec == std::errc() && last == value.data() + value.size();
    };
    std::int64_t seconds = 0;
    if (key == "producer_uid" && !has_uid) {
      uid_t uid = 0;
      if (!number(uid)) throw Error("'" + uri + "': producer_uid is a user id, got '" + std::string(value) + "'");
      parts.producer_uid = uid;
      has_uid = true;
    } else if (key == "wait_s" && !has_wait) {
      if (!number(seconds) || seconds < 1 || seconds > 3600)
        throw Error("'" + uri + "': wait_s is whole seconds from 1 to 3600, got '" + std::string(value) + "'");
      parts.wait = std::chrono::seconds(seconds);
      has_wait = true;
    } else {
      throw Error("'" + uri + "': the options are producer_uid=UID (the user divcamd runs as) and wait_s=SECONDS, "
                  "each once, joined by '&'; got '" + std::string(option) + "'");
    }
    if (amp == std::string_view::npos) return parts;
    options.remove_prefix(amp + 1);
  }
}

std::unique_ptr<FrameSource> open_shm_source(const std::string& uri, const SourceOptions& options) {
  const ShmUri parts = parse_shm_uri(uri);
  const auto deadline = Clock::now() + parts.wait;
  const auto remaining = [&] { return std::max(Clock::duration::zero(), deadline - Clock::now()); };
  const auto attach = [&] {
    try {
      return shm::Consumer::attach(parts.name, remaining(), {.producer_uid = parts.producer_uid});
    } catch (const Error& e) {
      throw Error(uri + ": " + e.what());
    }
  };
  // A segment left by a divcamd that has stopped holds its last frames: wait for a
  // successor rather than deliver those.
  shm::Consumer consumer = attach();
  while (!consumer.producer_alive()) {
    if (Clock::now() >= deadline) throw no_frame(uri, parts.wait, consumer);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    consumer = attach();
  }
  shm::ReceivedFrame first;
  if (!consumer.next(first, remaining())) throw no_frame(uri, parts.wait, consumer);
  return std::make_unique<ShmSource>(uri, parts.wait, std::move(consumer), std::move(first), options.max_frames);
}

}  // namespace divcam::capture
