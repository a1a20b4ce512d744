// `divcam shm-dump`: a consumer of a camera's shared-memory segment (docs/shm-protocol.md)
// printing one line (or JSON object) per frame, optionally saving the frames as PNG.
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <optional>
#include <opencv2/imgcodecs.hpp>

#include "command.hpp"
#include "divcam/core/error.hpp"
#include "divcam/image/convert.hpp"
#include "divcam/image/pixel_format.hpp"
#include "divcam/shm/consumer.hpp"
#include "output.hpp"

namespace divcam::cli {
namespace {

struct ShmDumpOptions {
  std::string name;
  std::uint64_t frames = 0;
  bool json = false;
  std::string save;
  double timeout_s = 10.0;
  std::optional<uid_t> producer_uid;
};

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// A frame's format by divcam's name ("YUV420"), a code divcam does not know as its fourcc.
std::string format_text(std::uint32_t code) {
  if (const auto format = image::from_fourcc(code)) return std::string(image::name(*format));
  return image::fourcc_text(code);
}

nlohmann::json frame_json(const shm::ReceivedFrame& f, std::int64_t read_ns) {
  const divcam_shm_frame& r = f.frame;
  const divcam_shm_measurement& m = r.measurement;
  const divcam_shm_geometry& g = r.geometry;
  const bool valid = (m.flags & DIVCAM_SHM_MEAS_DISTANCE_VALID) != 0;
  nlohmann::json rails = nlohmann::json::array();
  for (std::uint32_t i = 0; i < m.rails_valid && i < DIVCAM_SHM_RAIL_COUNT; ++i)
    rails.push_back({m.rails[i][0], m.rails[i][1], m.rails[i][2]});
  return {{"sequence", r.sequence},
          {"missed", f.missed},
          {"epoch", f.epoch},
          {"reattached", f.reattached},
          {"source_sequence", r.source_sequence},
          {"capture_ns", r.capture_ns},
          {"publish_ns", r.publish_ns},
          {"read_ns", read_ns},
          {"latency_ms", 1e-6 * static_cast<double>(read_ns - r.publish_ns)},
          {"pipeline_ms", 1e-6 * static_cast<double>(r.publish_ns - r.capture_ns)},
          {"format", format_text(r.fourcc)},
          {"width", r.width},
          {"height", r.height},
          {"alpha", r.alpha},
          {"geometry",
           {{"scale", g.scale},
            {"pixels_per_unit", g.pixels_per_unit},
            {"principal_x", g.principal_x},
            {"principal_y", g.principal_y},
            {"focal_c", g.focal_c},
            {"source_center_x", g.source_center_x},
            {"source_center_y", g.source_center_y},
            {"source_width", g.source_width},
            {"source_height", g.source_height}}},
          {"distance_m", valid ? nlohmann::json(m.distance_m) : nlohmann::json()},
          {"sigma_m", valid ? nlohmann::json(m.sigma_m) : nlohmann::json()},
          {"flags", m.flags},
          {"rails", rails}};
}

void print_text(const shm::ReceivedFrame& f, std::int64_t read_ns) {
  const divcam_shm_frame& r = f.frame;
  const divcam_shm_measurement& m = r.measurement;
  std::printf("seq %" PRIu64 " missed %" PRIu64 "%s capture %.6f publish %.6f latency %.3f ms ",
              r.sequence, f.missed, f.reattached ? " (new producer)" : "",
              1e-9 * static_cast<double>(r.capture_ns), 1e-9 * static_cast<double>(r.publish_ns),
              1e-6 * static_cast<double>(read_ns - r.publish_ns));
  if (m.flags & DIVCAM_SHM_MEAS_DISTANCE_VALID)
    std::printf("distance %.4f m sigma %.4f m\n", m.distance_m, m.sigma_m);
  else
    std::printf("distance -\n");
  std::fflush(stdout);
}

void save_png(const shm::ReceivedFrame& f, const std::filesystem::path& dir) {
  const image::FrameView view = f.view();
  cv::Mat image;
  if (view.format == image::PixelFormat::GREY)
    image::to_grey(view, image);
  else
    image::to_bgr(view, image);
  const auto path = dir / ("frame-" + std::to_string(f.epoch) + "-" +
                           std::to_string(f.frame.sequence) + ".png");
  if (!cv::imwrite(path.string(), image)) throw Error("cannot write " + path.string());
}

int run_shm_dump(const ShmDumpOptions& o) {
  if (!(o.timeout_s >= 0.0) || !std::isfinite(o.timeout_s))
    throw Error("--timeout " + std::to_string(o.timeout_s) + ": allowed a number of seconds >= 0");
  const auto timeout = o.timeout_s == 0.0
                           ? std::chrono::nanoseconds(-1)
                           : std::chrono::nanoseconds(static_cast<std::int64_t>(o.timeout_s * 1e9));
  if (!o.save.empty()) std::filesystem::create_directories(o.save);
  shm::Consumer consumer = shm::Consumer::attach(o.name, timeout, {.producer_uid = o.producer_uid});
  shm::ReceivedFrame frame;
  for (std::uint64_t n = 0; o.frames == 0 || n < o.frames; ++n) {
    if (!consumer.next(frame, timeout))
      throw Error("no frame from " + consumer.name() + " within " + std::to_string(o.timeout_s) +
                  " s (producer " + (consumer.producer_alive() ? "alive" : "not running") +
                  ", heartbeat " + std::to_string(1e-9 * static_cast<double>(consumer.heartbeat_age_ns())) +
                  " s ago)");
    const std::int64_t read_ns = monotonic_ns();
    if (o.json)
      print_json_line(frame_json(frame, read_ns));
    else
      print_text(frame, read_ns);
    if (!o.save.empty()) save_png(frame, o.save);
  }
  return 0;
}

const CommandRegistration registration{
    "shm-dump", "Read frames from a camera's shared memory and print one line per frame",
    [](CLI::App& app) {
      auto o = std::make_shared<ShmDumpOptions>();
      app.add_option("NAME", o->name, "shared-memory name (the daemon's publish.shm_name)")->required();
      app.add_option("--frames", o->frames, "stop after N frames (0: run until stopped)");
      app.add_flag("--json", o->json, "one JSON object per frame on stdout");
      app.add_option("--save", o->save, "save every frame as DIR/frame-EPOCH-SEQUENCE.png");
      app.add_option("--timeout", o->timeout_s,
                     "seconds to wait for the segment and for each frame (0: no limit)")
          ->capture_default_str();
      app.add_option("--producer-uid", o->producer_uid,
                     "also trust a segment owned by this uid (the user divcamd runs as); always trusted: "
                     "this user's and root's");
      return [o] { return run_shm_dump(*o); };
    }};

}  // namespace
}  // namespace divcam::cli
