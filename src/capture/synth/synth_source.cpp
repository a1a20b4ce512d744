#include "synth/synth_source.hpp"

#include <time.h>

#include <atomic>
#include <charconv>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#include "divcam/core/error.hpp"
#include "divcam/image/convert.hpp"
#include "divcam/image/pixel_format.hpp"
#include "divcam/synth/sequence.hpp"

namespace divcam::capture {
namespace {

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Shortest text that reads back as the same double.
std::string exact(double value) {
  char buffer[32];
  return {buffer, std::to_chars(buffer, buffer + sizeof buffer, value).ptr};
}

int positive(std::string_view key, std::string_view text, int max) {
  int value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || value < 1 || value > max)
    throw Error("synth source " + std::string(key) + "='" + std::string(text) + "': expected an integer in [1, " +
                std::to_string(max) + "]");
  return value;
}

// One run of frames: `count` frames of `settings`, looping if `loops`.
struct Segment {
  synth::SynthSettings settings;
  int count = 0;
};

class SynthSource final : public FrameSource {
 public:
  SynthSource(std::string uri, std::vector<Segment> segments, image::PixelFormat format,
              const SourceOptions& options)
      : uri_(std::move(uri)), segments_(std::move(segments)), format_(format), options_(options) {
    for (const Segment& s : segments_) total_ += s.count;
    frames_.resize(static_cast<std::size_t>(total_));
    renderer_ = std::thread([this] { render_all(); });
  }

  ~SynthSource() override {
    stop_ = true;
    ready_changed_.notify_all();
    renderer_.join();
  }

  SourceInfo info() const override {
    const synth::SynthSettings& first = segments_.front().settings;
    SourceInfo info;
    info.uri = uri_;
    info.backend = "synth";
    info.format = format_;
    info.width = first.camera.width;
    info.height = first.camera.height;
    info.fps = first.fps;
    // The truth every frame shares (per-frame poses move with the motion).
    const synth::SynthSettings& last = segments_.back().settings;
    info.metadata["truth.lens"] = synth::lens_name(first.camera.lens);
    if (const auto* division = std::get_if<synth::DivisionLens>(&first.camera.lens))
      info.metadata["truth.alpha"] = exact(division->alpha);
    info.metadata["truth.c"] = exact(first.camera.c);
    info.metadata["truth.scene"] = segments_.size() > 1 ? "demo" : (last.scene == synth::SceneKind::board ? "board" : "rails");
    if (last.scene == synth::SceneKind::rails) {
      info.metadata["truth.track_distance_m"] = exact(last.rails.track_distance);
      info.metadata["truth.gauge_m"] = exact(last.rails.gauge);
    }
    if (first.scene == synth::SceneKind::board) info.metadata["truth.board"] = board::format_board_spec(first.board);
    return info;
  }

  ReadStatus read(image::Frame& out, std::chrono::milliseconds timeout) override {
    if (options_.max_frames && delivered_ >= options_.max_frames) return ReadStatus::end_of_stream;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    const std::size_t slot = slot_of(delivered_);
    bool rendered_in_time = true;
    {
      std::unique_lock lock(mutex_);
      rendered_in_time = ready_ > slot;
      if (!ready_changed_.wait_until(lock, deadline, [&] { return ready_ > slot || failure_; })) {
        ++stats_.timeouts;
        return ReadStatus::timeout;
      }
      if (failure_) throw Error("synth source '" + uri_ + "': " + *failure_);
    }
    // Pace: frame n is due n / fps after the first.
    const std::int64_t now = monotonic_ns();
    if (delivered_ == 0) start_ns_ = now;
    const double fps = segments_.front().settings.fps;
    std::int64_t due = start_ns_ + static_cast<std::int64_t>(static_cast<double>(delivered_) * 1e9 / fps);
    if (!rendered_in_time && due < now) {
      // The renderer fell behind: the camera starts its schedule again from now rather
      // than delivering the frames it owes in one burst. (A reader that is late keeps the
      // schedule, as a camera's driver queue does.)
      start_ns_ += now - due;
      due = now;
    }
    if (due > now) {
      const auto wait = std::chrono::nanoseconds(due - now);
      if (std::chrono::steady_clock::now() + wait > deadline) {
        std::this_thread::sleep_until(deadline);
        ++stats_.timeouts;
        return ReadStatus::timeout;
      }
      std::this_thread::sleep_for(wait);
    }
    const image::FrameView view = frames_[slot].view();
    out.assign(view.format, view.width, view.height, view.stride, view.data);
    out.info.timestamp_ns = std::max(due, now);
    out.info.sequence = delivered_++;
    ++stats_.frames;
    return ReadStatus::frame;
  }

  SourceStats stats() const override { return stats_; }

 private:
  // Frame n's slot: segments play in order and the last one loops.
  std::size_t slot_of(std::uint64_t n) const {
    const int last = segments_.back().count;
    const auto before_last = static_cast<std::uint64_t>(total_ - last);
    if (n < before_last) return n;
    return static_cast<std::size_t>(before_last + (n - before_last) % static_cast<std::uint64_t>(last));
  }

  void render_all() {
    std::size_t slot = 0;
    try {
      for (const Segment& segment : segments_)
        for (int i = 0; i < segment.count && !stop_; ++i, ++slot) {
          const synth::SynthFrame frame = synth::render_frame(segment.settings, i);
          const int quality = segment.settings.effects.jpeg_quality > 0 ? segment.settings.effects.jpeg_quality : 90;
          image::from_mat(frame.image, format_, frames_[slot], quality);
          std::lock_guard lock(mutex_);
          ready_ = slot + 1;
          ready_changed_.notify_all();
        }
    } catch (const std::exception& e) {
      std::lock_guard lock(mutex_);
      failure_ = e.what();
      ready_changed_.notify_all();
    }
  }

  std::string uri_;
  std::vector<Segment> segments_;
  image::PixelFormat format_;
  SourceOptions options_;
  int total_ = 0;
  std::vector<image::Frame> frames_;  // slot i is written once, before ready_ passes it
  std::mutex mutex_;
  std::condition_variable ready_changed_;
  std::size_t ready_ = 0;
  std::optional<std::string> failure_;
  std::atomic<bool> stop_{false};
  std::thread renderer_;
  std::uint64_t delivered_ = 0;
  std::int64_t start_ns_ = 0;
  SourceStats stats_;
};

}  // namespace

std::unique_ptr<FrameSource> open_synth_source(const std::string& spec,
                                                        const SourceOptions& options) {
  const auto question = spec.find('?');
  const std::string scene = spec.substr(0, question);
  if (scene != "board" && scene != "rails" && scene != "demo")
    throw Error("synth source '" + spec + "': unknown scene '" + scene + "' (allowed: board, rails, demo)");
  synth::SynthSettings board, rails;
  board.scene = synth::SceneKind::board;
  rails.scene = synth::SceneKind::rails;
  for (synth::SynthSettings* s : {&board, &rails}) {
    s->camera.width = 640;
    s->camera.height = 360;
    s->fps = 15.0;
    s->motion = true;
    s->render.supersampling = 2;
  }
  image::PixelFormat format = image::PixelFormat::YUYV;
  int loop = 60, board_frames = 60;
  if (question != std::string::npos) {
    std::string_view query(spec);
    query.remove_prefix(question + 1);
    while (!query.empty()) {
      const auto amp = query.find('&');
      const std::string_view pair = query.substr(0, amp);
      query = amp == std::string_view::npos ? std::string_view() : query.substr(amp + 1);
      const auto eq = pair.find('=');
      if (eq == std::string_view::npos)
        throw Error("synth source '" + spec + "': '" + std::string(pair) + "' is not key=value");
      const auto key = pair.substr(0, eq), value = pair.substr(eq + 1);
      if (key == "format") {
        const auto f = image::parse_pixel_format(value);
        if (!f) throw Error("synth source format '" + std::string(value) + "': expected one of " + image::format_names());
        format = *f;
      } else if (key == "loop") {
        loop = positive(key, value, 10000);
      } else if (key == "board_frames") {
        board_frames = positive(key, value, 10000);
      } else {
        synth::apply_setting(board, key, value);
        synth::apply_setting(rails, key, value);
      }
    }
  }
  std::vector<Segment> segments;
  if (scene == "demo") {
    board.motion_period = board_frames / board.fps;
    segments.push_back({board, board_frames});
  }
  synth::SynthSettings& looping = scene == "board" ? board : rails;
  looping.motion_period = loop / looping.fps;
  segments.push_back({looping, loop});
  for (const Segment& s : segments) s.settings.validate();
  return std::make_unique<SynthSource>("synth:" + spec, std::move(segments), format, options);
}

}  // namespace divcam::capture
