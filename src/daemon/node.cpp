#include "divcam/daemon/node.hpp"

#include <pthread.h>
#include <signal.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <thread>

#include "divcam/capture/frame_source.hpp"
#include "divcam/core/error.hpp"
#include "divcam/daemon/frame_queue.hpp"
#include "divcam/daemon/http_endpoint.hpp"
#include "divcam/daemon/rail_stage.hpp"
#include "divcam/remap/remap.hpp"
#include "frame_formats.hpp"
#include "lens_keeper.hpp"
#include "node_status.hpp"
#include "publisher.hpp"
#include "service_loop.hpp"

namespace divcam::daemon {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr auto kReadTimeout = 100ms;  // bounds how long a stop waits for the capture thread
constexpr auto kFailureLogInterval = 5s;  // a frame failure is logged at most this often

std::int64_t clock_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::int64_t monotonic_ns() { return clock_ns(CLOCK_MONOTONIC); }

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

// Threads are named for `top -H` and `ps -L` (and the allocation test tells them apart).
void name_thread(const char* name) { pthread_setname_np(pthread_self(), name); }

}  // namespace

struct Node::Impl {
  Impl(Config c, std::string path, Metrics& m)
      : config(std::move(c)), config_path(std::move(path)), metrics(m), applied(config),
        live_rails(config.rails), lenses(config, config_path, metrics), rails_config(config.rails) {}

  Config config;  // as started; what a reload applies lives in the live_ fields
  std::string config_path;
  Metrics& metrics;

  std::unique_ptr<capture::FrameSource> source;
  capture::SourceInfo info;
  FrameQueue queue{static_cast<std::size_t>(config.source.queue_frames)};
  std::atomic<bool> stop{false};
  std::atomic<bool> processing_done{false};

  std::mutex state_mutex;  // guards stop_cause, stop_reason, live_rails
  std::optional<StopCause> stop_cause;  // the first cause wins
  std::string stop_reason;

  // Reloads (the caller's thread): the config as applied so far, and the live settings
  // handed to the processing thread.
  Config applied;
  RailsConfig live_rails;
  std::atomic<std::uint64_t> rails_generation{0};

  LensKeeper lenses;
  NodeStatus status{config.publish.shm_name, metrics, lenses};  // /status and STATUS=
  ServiceLoop service{metrics, status};  // made with the node: it reads $WATCHDOG_USEC then

  // Processing-thread state.
  std::optional<Publisher> publisher;  // from run(), which knows the output format
  std::unique_ptr<RailStage> rail_stage;
  RailsConfig rails_config;  // live_rails as of rails_seen
  std::uint64_t rails_seen = 0;
  std::uint64_t rail_readings_seen = 0;
  std::optional<RailReading> shown_reading;  // what measure_rails published with the frame
  int frame_width = 0, frame_height = 0;  // of the frames processed last
  image::PixelFormat out_format = image::PixelFormat::GREY;
  std::unique_ptr<remap::ThreadPool> remap_pool;  // undistort.threads, made once in run()
  remap::RemapOptions remap_options;
  FrameFormats formats;

  void set_stop_reason(StopCause cause, const std::string& reason) {
    std::lock_guard lock(state_mutex);
    if (stop_cause) return;
    stop_cause = cause;
    stop_reason = reason;
  }

  // -- the threads ----------------------------------------------------------------------

  void capture_loop() {
    name_thread("divcam-capture");
    std::uint64_t captured = 0;
    try {
      while (!stop) {
        image::Frame& frame = queue.back();
        const capture::ReadStatus status = source->read(frame, kReadTimeout);
        const capture::SourceStats s = source->stats();
        metrics.source_sequence_gaps = s.sequence_gaps;
        metrics.source_corrupt = s.corrupt;
        metrics.source_timeouts = s.timeouts;
        metrics.source_reconnects = s.reconnects;
        if (status == capture::ReadStatus::timeout) continue;
        if (status == capture::ReadStatus::end_of_stream) {
          set_stop_reason(StopCause::source_ended, "the source ended");
          break;
        }
        metrics.frames_captured++;
        if (config.source.lossless) {
          queue.post_when_free();
        } else if (queue.post()) {
          metrics.drop(DropReason::queue_full);
        }
        if (config.source.max_frames != 0 && ++captured >= config.source.max_frames) {
          set_stop_reason(StopCause::max_frames, "source.max_frames reached");
          break;
        }
      }
    } catch (const std::exception& e) {
      spdlog::error("capture: {}", e.what());
      set_stop_reason(StopCause::capture_failed, std::string("capture failed: ") + e.what());
    }
    queue.close();
  }

  // A frame that fails is dropped, counted and logged (at most every
  // kFailureLogInterval); the node stops only when frames have failed without a success
  // in between for source.fail_after_s.
  void processing_loop() {
    name_thread("divcam-process");
    const auto fail_after = std::chrono::duration<double>(config.source.fail_after_s);
    std::optional<Clock::time_point> failing_since;
    Clock::time_point next_log{};
    std::uint64_t unlogged = 0;
    while (!stop) {
      try {
        if (!queue.take(kReadTimeout)) {
          if (queue.closed()) break;
          publisher->heartbeat();  // consumers can tell a stalled camera from a dead node
          continue;
        }
        process(queue.front());
        metrics.frames_processed++;
        failing_since.reset();
      } catch (const std::exception& e) {
        metrics.drop(DropReason::processing_error);
        const auto now = Clock::now();
        if (!failing_since) failing_since = now;
        if (now - *failing_since >= fail_after) {
          spdlog::error("processing: every frame for {:.1f} s failed, the last with: {}", config.source.fail_after_s,
                        e.what());
          set_stop_reason(StopCause::processing_failed, std::string("processing failed: ") + e.what());
          break;
        }
        if (now < next_log) {
          ++unlogged;
          continue;
        }
        if (unlogged > 0) {
          spdlog::warn("frame {} dropped: {} ({} more dropped since the last message)", queue.front().info.sequence,
                       e.what(), unlogged);
        } else {
          spdlog::warn("frame {} dropped: {}", queue.front().info.sequence, e.what());
        }
        unlogged = 0;
        next_log = now + kFailureLogInterval;
      }
    }
    rail_stage.reset();  // its thread ends with the pipeline
    processing_done = true;
  }

  // At a frame boundary, when the frame size changed (a reconnect granted another size)
  // or the lens was built for another one: the lens, the segment and the stages that
  // depend on the size are built again.
  void follow_frame_size(const image::Frame& frame) {
    bool size_changed = false;
    if (frame.width() != frame_width || frame.height() != frame_height) {
      if (frame_width != 0)
        spdlog::warn("the frame size changed from {}x{} to {}x{}", frame_width, frame_height, frame.width(),
                     frame.height());
      frame_width = frame.width();
      frame_height = frame.height();
      rail_stage.reset();
      size_changed = true;
    }
    lenses.follow_frame_size(frame_width, frame_height, size_changed);
  }

  void process(const image::Frame& frame) {
    formats.next_frame();
    follow_frame_size(frame);
    const std::shared_ptr<const LensState> current = lenses.current();
    if (!current) {
      metrics.drop(DropReason::not_calibrated);
      publisher->heartbeat();  // the segment exists from the start: consumers see the node alive
      lenses.calibrate_with(formats.grey(frame));
      return;
    }
    publisher->open_for(current->map->width(), current->map->height());

    const auto t0 = Clock::now();
    const shm::SlotWriter slot = publisher->begin_frame();
    remap::remap(*current->map, formats.remappable(frame, out_format),
                 {out_format, {slot.pixels, slot.capacity}, slot.stride}, remap_options);
    metrics.undistort.observe(std::chrono::duration<double>(Clock::now() - t0).count());
    const divcam_shm_measurement measurement = measure_rails(frame, *current);
    // The overlay's lines are those of the undistorted frame.
    publisher->offer_frame(slot, current->geometry,
                           config.undistort.enabled && shown_reading ? &*shown_reading : nullptr);
    publisher->commit_frame({frame.info.timestamp_ns, frame.info.sequence,
                            config.undistort.enabled ? current->alpha() : 0.0, 0, current->geometry},
                           measurement);
    metrics.frames_published++;
    const std::int64_t published_ns = monotonic_ns();
    metrics.last_frame_monotonic_ns = published_ns;
    metrics.last_frame_unix_ns = clock_ns(CLOCK_REALTIME);
    metrics.capture_to_publish.observe(static_cast<double>(published_ns - frame.info.timestamp_ns) * 1e-9);
  }

  // The measurement published with `frame`: its own when the rails stage measured it
  // (always, for lossless sources), else the newest one, flagged as from an earlier frame.
  divcam_shm_measurement measure_rails(const image::Frame& frame, const LensState& current) {
    shown_reading.reset();
    divcam_shm_measurement none{};
    if (lenses.board_in_view([&]() -> const cv::Mat& { return formats.grey(frame); })) {
      none.flags |= DIVCAM_SHM_MEAS_BOARD_IN_VIEW;
      return none;
    }
    if (const std::uint64_t g = rails_generation; g != rails_seen) {  // a reload changed [rails]
      rails_seen = g;
      rail_stage.reset();
      std::lock_guard lock(state_mutex);
      rails_config = live_rails;
    }
    if (!rails_config.enabled) {
      none.flags |= DIVCAM_SHM_MEAS_RAILS_DISABLED;
      return none;
    }
    if (!rail_stage)
      rail_stage = std::make_unique<RailStage>(frame.width(), frame.height(), rails_config, config.source.lossless,
                                               metrics);
    if (rail_stage->wants(frame.info.timestamp_ns))
      rail_stage->offer(formats.grey(frame), frame.info.sequence, frame.info.timestamp_ns,
                        {current.generation, current.alpha(), current.calibration.center_px});
    const RailReading reading = rail_stage->latest();
    if (reading.count == 0) return none;  // nothing measured yet
    if (reading.count != rail_readings_seen) {
      rail_readings_seen = reading.count;
      status.set_latest(reading.summary);
    }
    shown_reading = reading;
    divcam_shm_measurement out = reading.shm;
    if (reading.source_sequence != frame.info.sequence) out.flags |= DIVCAM_SHM_MEAS_FROM_EARLIER_FRAME;
    return out;
  }

  // Applies the live keys of the file (plan_reload), warns about the others. The lens is
  // read again even when its keys did not change: a calibration file may have.
  void reload() {
    try {
      const Config next = load_config(config_path);
      const ReloadPlan plan = plan_reload(applied, next);
      auto next_lens = lenses.reloaded(next);
      {
        std::lock_guard lock(state_mutex);
        live_rails = next.rails;
      }
      lenses.apply_reload(std::move(next_lens), next.undistort.policy);
      if (std::any_of(plan.live.begin(), plan.live.end(), [](const std::string& k) { return k.starts_with("rails."); }))
        rails_generation++;
      if (next.calibration.alpha || !next.calibration.file.empty()) {
        applied.calibration.alpha = next.calibration.alpha;
        applied.calibration.file = next.calibration.file;
      }
      applied.undistort.policy = next.undistort.policy;
      applied.rails = next.rails;
      applied.logging = next.logging;
      if (!plan.restart.empty())
        spdlog::warn("reload: {} changed; restart divcamd to apply", joined(plan.restart));
      spdlog::info("reloaded {}: {}", config_path,
                   plan.live.empty() ? "no live setting changed" : "applied " + joined(plan.live));
      spdlog::default_logger()->set_level(spdlog::level::from_str(next.logging.level));  // after saying so
    } catch (const std::exception& e) {
      spdlog::error("reload failed, keeping the running configuration: {}", e.what());
    }
  }
};

int exit_code(StopCause cause) {
  switch (cause) {
    case StopCause::capture_failed:
    case StopCause::processing_failed: return 1;
    case StopCause::source_ended:
    case StopCause::max_frames:
    case StopCause::signal: return 0;
  }
  return 1;
}

Node::Node(Config config, std::string config_path)
    : impl_(std::make_unique<Impl>(std::move(config), std::move(config_path), metrics_)) {}

Node::~Node() = default;

NodeSummary Node::run() {
  Impl& s = *impl_;
  capture::SourceOptions so;
  so.loop = s.config.source.loop;
  so.real_time = s.config.source.real_time;
  s.source = capture::open_source(s.config.source.uri, so);
  s.info = s.source->info();
  s.status.set_source(s.info);
  if (const auto format = image::parse_pixel_format(s.config.undistort.format)) {
    s.out_format = *format;
  } else {
    throw Error("[undistort] format '" + s.config.undistort.format + "' is not a pixel format");
  }
  if (s.config.undistort.threads > 1) {
    s.remap_pool = std::make_unique<remap::ThreadPool>(s.config.undistort.threads);
    s.remap_options.pool = s.remap_pool.get();
  }
  spdlog::info("source {} ({}): {} {}x{} at {:.1f} fps", s.info.uri, s.info.backend,
               image::name(s.info.format), s.info.width, s.info.height, s.info.fps);
  s.lenses.start(s.info);
  // The name first: a second node with it fails here, not after calibrating.
  s.publisher.emplace(s.config.publish, s.out_format, s.config.http.stream_width, s.config.http.stream_overlay);
  s.publisher->open(s.info.width, s.info.height);

  std::unique_ptr<HttpEndpoint> http;
  if (s.config.http.enabled) {
    HttpLimits limits;
    limits.stream_period = std::chrono::milliseconds(static_cast<long>(std::lround(1000.0 / s.config.http.stream_fps)));
    http = std::make_unique<HttpEndpoint>(
        s.config.http.bind, s.config.http.port,
        HttpHandlers{.metrics = [this] { return metrics_.prometheus_text(); },
                     .status = [&] { return s.status.json(); },
                     .snapshot = [&] { return s.publisher->snapshot(); },
                     .stream_frame = [&] { return s.publisher->stream_frame(); },
                     .health = [&] { return s.status.unwell(monotonic_ns()); }},
        limits);
    spdlog::info("HTTP on {}:{} (/, /stream, /status, /healthz, /metrics, /snapshot.jpg)", s.config.http.bind,
                 http->port());
  }

  std::thread capture([&] { s.capture_loop(); });
  std::thread processing([&] { s.processing_loop(); });

  const int signal = s.service.run([&] { return s.processing_done.load(); }, [&] { s.reload(); });
  if (signal != 0) s.set_stop_reason(StopCause::signal, signal == SIGTERM ? "SIGTERM" : "SIGINT");

  s.stop = true;
  s.queue.close();
  capture.join();
  processing.join();
  http.reset();
  s.publisher->heartbeat();

  NodeSummary summary = s.status.summary();
  std::lock_guard lock(s.state_mutex);
  summary.stop_cause = s.stop_cause.value_or(StopCause::signal);
  summary.stop_reason = s.stop_reason;
  return summary;
}

}  // namespace divcam::daemon
