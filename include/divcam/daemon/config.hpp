// divcamd's configuration (/etc/divcam/NAME.toml). Every field has a default that makes
// the daemon run on the synthetic demo camera; every value read is validated.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "divcam/rails/rail_meter.hpp"

namespace divcam::daemon {

struct SourceConfig {
  std::string uri = "synth:demo";  // any source URI (see capture::open_source)
  bool loop = false;               // replay sources: start again at the end
  bool real_time = true;           // replay sources: pace by timestamps
  // Process every frame, making the source wait for a slow stage (replays), instead of
  // always taking the freshest frame and counting the rest as dropped (live cameras).
  bool lossless = false;
  // Frames that may wait between capture and processing; when full, the oldest is
  // dropped. Absorbs short stalls of the processing thread; bounds the latency.
  int queue_frames = 4;
  std::uint64_t max_frames = 0;    // stop after this many frames (0: run until stopped)
  // A frame that fails to process (undecodable, ...) is dropped and counted; only when
  // every frame has failed for this many seconds does the node stop, with a non-zero exit.
  double fail_after_s = 5.0;
};

struct CalibrationConfig {
  std::string file;            // a calibration TOML from `divcam calibrate`; or
  std::string board;           // calibrate at start from this board in view: a spec
                               // (kalibr:6x6:0.088:0.3) or a Kalibr YAML / TOML file
  int frames = 8;              // frames that must see the board
  std::optional<double> alpha; // or a fixed alpha
};

struct UndistortConfig {
  bool enabled = true;            // false: the source frames are published as they come
  std::string policy = "center";  // center | fit | crop | scale:S
  std::string format = "GREY";    // output pixel format in shared memory
  int threads = 1;                // remap threads: the processing thread and threads - 1 workers
};

struct RailsConfig {
  bool enabled = true;
  // The meter's options the [rails] keys set (rails/rail_meter.hpp), the others at their
  // defaults: gauge_m, min_distance_m, max_distance_m, max_roll_deg (SelectionOptions),
  // max_sigma_m, pair, polarity (RidgeOptions), and roll_deg and track_width, as `divcam
  // measure --json` learns them from a recording of this camera (without them the stage
  // learns the roll from the frames it measures).
  rails::RailMeterOptions meter;
  // Measurements per second at most (0: as often as the rails stage keeps up). Live
  // sources measure beside the stream, so a slow measurement never costs frames.
  double max_rate_hz = 0.0;
};

struct PublishConfig {
  std::string shm_name = "divcam-demo";
  int slots = 4;
  std::string group;              // owner group of the segment ("" = the daemon's)
  std::uint32_t mode = 0640;
};

struct HttpConfig {
  bool enabled = true;
  std::string bind = "127.0.0.1";  // a non-loopback address needs expose = true
  bool expose = false;
  int port = 8081;
  double stream_fps = 5.0;  // frames a second of /stream
  int stream_width = 640;   // /stream's frames, scaled to this width (0: the frames' own)
  // /stream's frames show the rails of the newest measurement (with [undistort] enabled,
  // where they are straight lines) and its distance or why there is none.
  bool stream_overlay = false;
};

struct LoggingConfig {
  std::string level = "info";     // trace | debug | info | warn | error
};

struct Config {
  SourceConfig source;
  CalibrationConfig calibration;
  UndistortConfig undistort;
  RailsConfig rails;
  PublishConfig publish;
  HttpConfig http;
  LoggingConfig logging;
};

// Reads and validates a config file; errors name the file, line, key, value and what is
// allowed; unknown keys and sections are errors.
Config load_config(const std::string& path);

// Checks what the file alone does not show, without opening a camera: a lens is given, a
// replay or synthetic source opens (a camera's URI is parsed), the calibration file reads
// and fits the source's frame size, the publishing group exists. Throws divcam::Error
// naming `path` and the key. `divcamd --check-config` runs load_config and this.
void check_config(const Config& config, const std::string& path);

// What a reload (SIGHUP) does with a changed config: `live` keys are applied at once
// (calibration.alpha and file, undistort.policy, rails.*, logging.level); the `restart`
// keys take effect only when divcamd restarts.
struct ReloadPlan {
  std::vector<std::string> live;
  std::vector<std::string> restart;
};
ReloadPlan plan_reload(const Config& running, const Config& next);

}  // namespace divcam::daemon
