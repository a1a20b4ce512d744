// `divcam record`: records any source (camera, synthetic camera, video, images, another
// recording) into an MCAP file, frames exactly as the source delivers them.
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <exception>
#include <memory>
#include <optional>

#include "command.hpp"
#include "progress.hpp"
#include "divcam/calib/calibration_file.hpp"
#include "divcam/calib/export.hpp"
#include "divcam/capture/frame_source.hpp"
#include "divcam/core/error.hpp"
#include "divcam/record/recording.hpp"
#include "output.hpp"

namespace divcam::cli {
namespace {

struct RecordOptions {
  std::string source;
  std::string output;
  std::uint64_t frames = 0;  // 0: until the source ends or SIGINT/SIGTERM
  double seconds = 0.0;      // 0: no limit
  std::string calibration;
  std::string schema = "foxglove";
  bool real_time = false;
  bool loop = false;
  bool json = false;
};

// A live source without frames for this long has failed.
constexpr auto kStallLimit = std::chrono::seconds(10);

std::atomic<bool> g_interrupted{false};

// The calibration as Metadata entries: the values a consumer needs, plus the file itself.
record::StringMap calibration_entries(const calib::Calibration& c, const std::string& path) {
  return {{"model", std::string(calib::name(c.model))},
          {"alpha", std::to_string(c.alpha)},
          {"alpha_sigma", std::to_string(c.alpha_sigma)},
          {"width", std::to_string(c.width)},
          {"height", std::to_string(c.height)},
          {"center_du", std::to_string(c.center_px.x())},
          {"center_dv", std::to_string(c.center_px.y())},
          {"file", path},
          {"toml", calib::format_calibration(c)}};
}

// The raw frames' camera for /divcam/camera_info: the pinhole camera with the rational
// polynomial fitted to the lens (calib/export.hpp; within 2e-4 px for alpha = -0.3 over
// 1280x720), as `divcam export --format ros` writes it; nullopt, with the reason on
// stderr, for a calibration without a focal length or beyond the model's reach.
std::optional<record::CameraCalibration> camera_calibration(const calib::Calibration& c, const std::string& path) {
  calib::PinholeCamera camera;
  try {
    camera = calib::fit_raw_camera(c, calib::DistortionModel::rational_polynomial);
  } catch (const Error& e) {
    std::fprintf(stderr, "record: %s: no %s: %s\n", path.c_str(), std::string(record::kCameraInfoTopic).c_str(),
                 e.what());
    return std::nullopt;
  }
  record::CameraCalibration out;
  out.width = static_cast<std::uint32_t>(camera.width);
  out.height = static_cast<std::uint32_t>(camera.height);
  out.distortion_model = std::string(calib::name(camera.model));
  out.D = camera.coefficients;
  out.K = {camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1};
  out.P = {camera.fx, 0, camera.cx, 0, 0, camera.fy, camera.cy, 0, 0, 0, 1, 0};
  return out;
}

std::string recorded(std::uint64_t frames, double span_s, std::uint64_t bytes) {
  char text[96];
  std::snprintf(text, sizeof text, "record: %llu frames, %.2f s, %.1f MB", static_cast<unsigned long long>(frames),
                span_s, static_cast<double>(bytes) / 1e6);
  return text;
}

int run_record(const RecordOptions& o) {
  if (o.frames == 0 && o.seconds <= 0.0 && o.loop)
    throw Error("--loop records forever: give --frames N or --seconds S");
  capture::SourceOptions source_options;
  source_options.loop = o.loop;
  source_options.real_time = o.real_time;
  source_options.max_frames = o.frames;
  auto source = capture::open_source(o.source, source_options);
  const auto info = source->info();

  const bool live = info.backend != "replay";
  record::RecordingOptions recording;
  recording.image_schemas = o.schema == "ros2" ? record::ImageSchemas::ros2 : record::ImageSchemas::foxglove;
  record::RecordingWriter writer(o.output, recording);
  auto source_metadata = info.metadata;
  source_metadata["source.uri"] = info.uri;
  source_metadata["source.backend"] = info.backend;
  writer.write_metadata({std::string(record::kSourceMetadata), source_metadata});
  std::optional<record::CameraCalibration> camera;
  if (!o.calibration.empty()) {
    // The calibration describes the raw camera; a source of undistorted frames (a running
    // divcamd's shm:) would get a distortion model its frames no longer have.
    if (const auto it = info.metadata.find("frames.undistorted"); it != info.metadata.end() && it->second == "true")
      throw Error("--calibration describes a distorted camera, and " + o.source +
                  " delivers undistorted frames: record without --calibration (the recording's divcam.source "
                  "metadata holds the frames' output geometry)");
    const auto c = calib::read_calibration(o.calibration);
    writer.write_calibration(calibration_entries(c, o.calibration));
    camera = camera_calibration(c, o.calibration);
  }

  // SIGINT (Ctrl-C) and SIGTERM (kill, systemd, a container's stop) both end the
  // recording at a frame boundary, so the file gets its summary and footer.
  g_interrupted = false;
  const auto on_signal = [](int) { g_interrupted = true; };
  const auto previous_int = std::signal(SIGINT, on_signal);
  const auto previous_term = std::signal(SIGTERM, on_signal);
  image::Frame frame;
  std::int64_t first_ns = 0;
  std::int64_t replay_offset_ns = 0;  // log time - timestamp of a replayed file's frames
  double span_s = 0.0;
  auto last_frame_time = std::chrono::steady_clock::now();
  Progress progress;
  // A source that fails mid-recording (a camera unplugged, divcamd stopped) still leaves a
  // complete file with everything recorded before the failure, which is then reported.
  std::exception_ptr failure;
  try {
    while (!g_interrupted && (o.frames == 0 || writer.frames() < o.frames)) {
      const auto status = source->read(frame, std::chrono::milliseconds(500));
      const auto now = std::chrono::steady_clock::now();
      if (status == capture::ReadStatus::end_of_stream) break;
      if (status == capture::ReadStatus::timeout) {
        if (now - last_frame_time > kStallLimit)
          throw Error(o.source + " delivered no frame for " + std::to_string(kStallLimit.count()) + " s");
        continue;
      }
      last_frame_time = now;
      if (writer.frames() == 0) first_ns = frame.info.timestamp_ns;
      const double t = static_cast<double>(frame.info.timestamp_ns - first_ns) * 1e-9;
      if (o.seconds > 0.0 && t >= o.seconds) break;  // --seconds counts capture time
      // The MCAP log time is the realtime clock at capture: a live source's timestamps are
      // CLOCK_MONOTONIC; a replayed file's are its own, so it is logged from when its first
      // frame is recorded on, spaced as its timestamps are (which the recording's rate
      // in the summary then reflects).
      if (writer.frames() == 0 && !live)
        replay_offset_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::system_clock::now().time_since_epoch())  // CLOCK_REALTIME
                               .count() -
                           first_ns;
      const auto log_time = live ? record::realtime_at(frame.info.timestamp_ns)
                                 : static_cast<std::uint64_t>(frame.info.timestamp_ns + replay_offset_ns);
      if (camera && writer.frames() == 0) {
        // The lens holds for the frames of its size (Eq. 1 normalises by the frame).
        if (camera->width == static_cast<std::uint32_t>(frame.width()) &&
            camera->height == static_cast<std::uint32_t>(frame.height()))
          writer.write_camera_calibration(*camera, frame.info.timestamp_ns, log_time);
        else
          std::fprintf(stderr, "record: %s is for %ux%u frames, the source's are %dx%d: no %s\n",
                       o.calibration.c_str(), camera->width, camera->height, frame.width(), frame.height(),
                       std::string(record::kCameraInfoTopic).c_str());
      }
      writer.write_frame(frame.view(), frame.info, log_time);
      span_s = t;
      progress.update([&] { return recorded(writer.frames(), span_s, writer.bytes_written()); });
    }
  } catch (const std::exception&) {
    failure = std::current_exception();
  }
  std::signal(SIGINT, previous_int);
  std::signal(SIGTERM, previous_term);
  try {
    writer.close();
  } catch (const std::exception&) {
    if (!failure) throw;  // the source's failure is the one to report
  }
  progress.end();
  std::fprintf(stderr, "%s\n", recorded(writer.frames(), span_s, writer.bytes_written()).c_str());
  if (failure) std::rethrow_exception(failure);

  const auto stats = source->stats();
  if (o.json) {
    print_json_line({{"output", o.output},
                     {"source", info.uri},
                     {"frames", writer.frames()},
                     {"seconds", span_s},
                     {"bytes", writer.bytes_written()},
                     {"sequence_gaps", stats.sequence_gaps},
                     {"corrupt", stats.corrupt},
                     {"interrupted", g_interrupted.load()}});
  } else {
    std::printf("%s: %llu frames of %s over %.3f s\n", o.output.c_str(),
                static_cast<unsigned long long>(writer.frames()), info.uri.c_str(), span_s);
  }
  return 0;
}

const CommandRegistration registration{
    "record", "Record a source (camera, synth:, video, images, recording) into an MCAP file",
    [](CLI::App& app) {
      auto o = std::make_shared<RecordOptions>();
      app.add_option("SOURCE", o->source,
                     "synth:rails, v4l2:/dev/video0, libcamera:0, shm:cam0 (a running divcamd), rec.mcap, video.mp4, "
                     "image.png, 'frames/*.png'")
          ->required();
      app.add_option("-o,--output", o->output, "the MCAP file to write")->required();
      // Given explicitly, a limit must be one: 0, a negative or a non-finite count would
      // otherwise mean "no limit" and record until the disk is full.
      auto* frames = app.add_option("--frames", o->frames, "stop after N frames (N >= 1)")
                         ->check(CLI::Validator(
                             [](std::string& value) -> std::string {
                               std::uint64_t n = 0;
                               if (!CLI::detail::lexical_cast(value, n) || n == 0)
                                 return "must be a whole number of at least 1, got '" + value +
                                        "' (leave it out to record until the source ends or SIGINT/SIGTERM)";
                               return {};
                             },
                             "N>=1"));
      app.add_option("--seconds", o->seconds, "stop after S seconds of capture time (S > 0)")
          ->check(CLI::Validator(
              [](std::string& value) -> std::string {
                double s = 0.0;
                if (!CLI::detail::lexical_cast(value, s) || !std::isfinite(s) || s <= 0.0)
                  return "must be a finite number above 0, got '" + value +
                         "' (leave it out to record until the source ends or SIGINT/SIGTERM)";
                return {};
              },
              "S>0"))
          ->excludes(frames);
      app.add_option("--calibration", o->calibration,
                     "a calibration file to store as metadata and, for frames of its size, as the "
                     "foxglove.CameraCalibration of /divcam/camera_info")
          ->check(CLI::ExistingFile);
      app.add_option("--schema", o->schema,
                     "frames as Foxglove's foxglove.RawImage / CompressedImage (protobuf) or ROS 2's "
                     "sensor_msgs/msg/Image / CompressedImage (cdr)")
          ->capture_default_str()
          ->check(CLI::IsMember({"foxglove", "ros2"}));
      app.add_flag("--real-time", o->real_time, "replay file sources at their recorded rate");
      app.add_flag("--loop", o->loop, "replay file sources in a loop (needs --frames or --seconds)");
      app.add_flag("--json", o->json, "print the result as one JSON object");
      return [o] { return run_record(*o); };
    }};

}  // namespace
}  // namespace divcam::cli
