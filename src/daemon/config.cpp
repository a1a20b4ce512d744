#include "divcam/daemon/config.hpp"

#include <arpa/inet.h>
#include <grp.h>

#include <algorithm>
#include <cctype>
#include <sstream>

#include "divcam/board/board_files.hpp"
#include "divcam/calib/calibration_file.hpp"
#include "divcam/calib/lens.hpp"
#include "divcam/capture/frame_source.hpp"
#include "divcam/capture/libcamera_source.hpp"
#include "divcam/capture/v4l2_options.hpp"
#include "divcam/core/error.hpp"
#include "divcam/core/toml_reader.hpp"
#include "divcam/remap/output_geometry.hpp"
#include "divcam/remap/remap.hpp"

namespace divcam::daemon {
namespace {

void read_source(TomlTable& t, SourceConfig& c) {
  if (auto v = t.string("uri")) {
    if (v->empty()) t.fail("uri", "a source URI is required (e.g. synth:demo, v4l2:/dev/video0)");
    c.uri = *v;
  }
  if (auto v = t.boolean("loop")) c.loop = *v;
  if (auto v = t.boolean("real_time")) c.real_time = *v;
  if (auto v = t.boolean("lossless")) c.lossless = *v;
  if (auto v = t.integer_in("queue_frames", 1, 64)) c.queue_frames = static_cast<int>(*v);
  if (auto v = t.integer_in("max_frames", 0, INT64_MAX)) c.max_frames = static_cast<std::uint64_t>(*v);
  if (auto v = t.number_in("fail_after_s", 0.1, 3600.0)) c.fail_after_s = *v;
}

void read_calibration(TomlTable& t, CalibrationConfig& c) {
  if (auto v = t.string("file")) c.file = *v;
  if (auto v = t.string("board")) {
    try {
      board::load_board(*v);  // a bad board must fail --check-config, not the first frame
    } catch (const Error& e) {
      t.fail("board", e.what());
    }
    c.board = *v;
  }
  if (auto v = t.integer_in("frames", 1, 1000)) c.frames = static_cast<int>(*v);
  if (auto v = t.number_in("alpha", -2.0, 2.0)) c.alpha = *v;
  const int given = !c.file.empty() + !c.board.empty() + c.alpha.has_value();
  if (given > 1) t.fail(c.alpha ? "alpha" : "board", "give only one of file, board or alpha");
}

void read_undistort(TomlTable& t, UndistortConfig& c) {
  if (auto v = t.boolean("enabled")) c.enabled = *v;
  if (auto v = t.string("policy")) {
    try {
      remap::parse_output_geometry(*v);
    } catch (const Error&) {
      t.fail("policy", "allowed: center, fit, crop, scale:S with a number S > 0");
    }
    c.policy = *v;
  }
  std::vector<std::string> formats;  // what the remap writes
  for (const image::PixelFormat f : remap::output_formats()) formats.emplace_back(image::name(f));
  if (auto v = t.choice("format", formats)) c.format = *v;
  if (auto v = t.integer_in("threads", 1, 64)) c.threads = static_cast<int>(*v);
}

template <std::size_t N>
std::vector<std::string> strings(const std::array<std::string_view, N>& names) {
  return {names.begin(), names.end()};
}

// The meter's options are checked where the meter checks them (rails::check_options),
// after the values of the table are read.
void read_rails(TomlTable& t, RailsConfig& c) {
  rails::RailMeterOptions& meter = c.meter;
  if (auto v = t.boolean("enabled")) c.enabled = *v;
  if (auto v = t.number_in("gauge_m", 0.3, 3.0)) meter.selection.gauge_m = *v;  // railway gauges, as measured
  if (auto v = t.number("min_distance_m")) meter.selection.min_distance_m = *v;
  if (auto v = t.number("max_distance_m")) meter.selection.max_distance_m = *v;
  if (auto v = t.number("max_roll_deg")) meter.selection.max_roll_deg = *v;
  if (auto v = t.number("max_sigma_m")) meter.max_sigma_m = *v;
  if (auto v = t.number_in("max_rate_hz", 0.0, 1000.0)) c.max_rate_hz = *v;
  if (auto v = t.choice("pair", strings(rails::kPairChoiceNames))) meter.pair = *rails::parse_pair_choice(*v);
  if (auto v = t.choice("polarity", strings(rails::kPolarityNames))) meter.ridges.polarity = *rails::parse_polarity(*v);
  if (auto v = t.number("roll_deg")) meter.roll_deg = *v;
  if (auto v = t.number("track_width")) meter.track_width = *v;
  if (auto v = t.number("sleeper_period_u")) meter.sleeper_period_u = *v;
  if (auto v = t.integer_in("track_gap_frames", 0, 1000)) meter.track_gap_frames = static_cast<std::size_t>(*v);
  if (auto v = t.integer_in("sleeper_gap_frames", 0, 1000)) meter.sleeper_gap_frames = static_cast<std::size_t>(*v);
  if (const auto problem = rails::check_options(meter)) t.fail(problem->option, problem->message);
}

void read_publish(TomlTable& t, PublishConfig& c) {
  if (auto v = t.string("shm_name")) {
    const bool plain = std::all_of(v->begin(), v->end(), [](unsigned char ch) {
      return std::isalnum(ch) || ch == '-' || ch == '_' || ch == '.';
    });
    if (v->empty() || v->size() > 200 || !plain || v->front() == '.')
      t.fail("shm_name", "allowed: 1 to 200 letters, digits, '-', '_' and '.', not starting with '.'");
    c.shm_name = *v;
  }
  if (auto v = t.integer_in("slots", 2, 64)) c.slots = static_cast<int>(*v);
  if (auto v = t.string("group")) c.group = *v;
  if (auto v = t.string("mode")) {
    std::size_t used = 0;
    unsigned long mode = 0;
    try {
      mode = std::stoul(*v, &used, 8);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != v->size() || mode > 0777 || (mode & 0600) != 0600)
      t.fail("mode", "allowed: an octal mode string such as \"0640\" that the owner can read and write");
    if (mode & 0022) t.fail("mode", "consumers map the segment read-only: no write access for group or others");
    c.mode = static_cast<std::uint32_t>(mode);
  }
}

void read_http(TomlTable& t, HttpConfig& c) {
  if (auto v = t.boolean("enabled")) c.enabled = *v;
  if (auto v = t.boolean("expose")) c.expose = *v;
  if (auto v = t.string("bind")) {
    unsigned char address[16];
    bool loopback = false;
    if (inet_pton(AF_INET, v->c_str(), address) == 1) {
      loopback = address[0] == 127;
    } else if (inet_pton(AF_INET6, v->c_str(), address) == 1) {
      const unsigned char one[16] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1};
      loopback = std::equal(address, address + 16, one);
    } else {
      t.fail("bind", "allowed: a numeric IPv4 or IPv6 address such as 127.0.0.1 or ::1");
    }
    // The snapshot shows what the camera sees: beyond this machine only when asked for.
    if (!loopback && !c.expose)
      t.fail("bind", "is not a loopback address: set http.expose = true to serve beyond this machine (and allow "
                     "the address in divcam@.service's IPAddressAllow)");
    c.bind = *v;
  }
  if (auto v = t.integer_in("port", 0, 65535)) c.port = static_cast<int>(*v);
  if (auto v = t.number_in("stream_fps", 0.1, 60.0)) c.stream_fps = *v;
  if (auto v = t.boolean("stream_overlay")) c.stream_overlay = *v;
  if (auto v = t.integer_in("stream_width", 0, 16384)) {
    if (*v > 0 && *v < 16) t.fail("stream_width", "allowed: 0 (the frames' own width) or 16 to 16384 pixels");
    c.stream_width = static_cast<int>(*v);
  }
}

void read_logging(TomlTable& t, LoggingConfig& c) {
  if (auto v = t.choice("level", {"trace", "debug", "info", "warn", "error"})) c.level = *v;
}

template <typename Section, typename Reader>
void read_section(TomlTable& root, const char* name, Section& section, Reader reader) {
  if (auto table = root.table(name)) {
    reader(*table, section);
    table->reject_unknown_keys();
  }
}

}  // namespace

Config load_config(const std::string& path) {
  const toml::table document = TomlTable::parse_file(path);
  TomlTable root(document, path);
  Config config;
  read_section(root, "source", config.source, read_source);
  read_section(root, "calibration", config.calibration, read_calibration);
  read_section(root, "undistort", config.undistort, read_undistort);
  read_section(root, "rails", config.rails, read_rails);
  read_section(root, "publish", config.publish, read_publish);
  read_section(root, "http", config.http, read_http);
  read_section(root, "logging", config.logging, read_logging);
  root.reject_unknown_keys();
  return config;
}

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& key, const std::string& value,
                       const std::string& why) {
  throw Error(path + ": key '" + key + "' = '" + value + "': " + why);
}

// Every key with its value as text, in file order: what plan_reload compares.
std::vector<std::pair<std::string, std::string>> key_values(const Config& c) {
  std::vector<std::pair<std::string, std::string>> out;
  auto add = [&](const char* key, const auto& value) {
    std::ostringstream text;
    text.precision(17);
    using T = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<T, std::optional<double>>) {
      if (value) text << *value;
    } else if constexpr (std::is_enum_v<T>) {
      text << rails::name(value);
    } else {
      text << value;
    }
    out.emplace_back(key, text.str());
  };
  add("source.uri", c.source.uri);
  add("source.loop", c.source.loop);
  add("source.real_time", c.source.real_time);
  add("source.lossless", c.source.lossless);
  add("source.queue_frames", c.source.queue_frames);
  add("source.max_frames", c.source.max_frames);
  add("source.fail_after_s", c.source.fail_after_s);
  add("calibration.file", c.calibration.file);
  add("calibration.board", c.calibration.board);
  add("calibration.frames", c.calibration.frames);
  add("calibration.alpha", c.calibration.alpha);
  add("undistort.enabled", c.undistort.enabled);
  add("undistort.policy", c.undistort.policy);
  add("undistort.format", c.undistort.format);
  add("undistort.threads", c.undistort.threads);
  add("rails.enabled", c.rails.enabled);
  const rails::RailMeterOptions& meter = c.rails.meter;
  add("rails.gauge_m", meter.selection.gauge_m);
  add("rails.min_distance_m", meter.selection.min_distance_m);
  add("rails.max_distance_m", meter.selection.max_distance_m);
  add("rails.max_roll_deg", meter.selection.max_roll_deg);
  add("rails.max_sigma_m", meter.max_sigma_m);
  add("rails.pair", meter.pair);
  add("rails.polarity", meter.ridges.polarity);
  add("rails.roll_deg", meter.roll_deg);
  add("rails.track_width", meter.track_width);
  add("rails.sleeper_period_u", meter.sleeper_period_u);
  add("rails.max_rate_hz", c.rails.max_rate_hz);
  add("publish.shm_name", c.publish.shm_name);
  add("publish.slots", c.publish.slots);
  add("publish.group", c.publish.group);
  add("publish.mode", c.publish.mode);
  add("http.enabled", c.http.enabled);
  add("http.bind", c.http.bind);
  add("http.expose", c.http.expose);
  add("http.port", c.http.port);
  add("http.stream_fps", c.http.stream_fps);
  add("http.stream_width", c.http.stream_width);
  add("http.stream_overlay", c.http.stream_overlay);
  add("logging.level", c.logging.level);
  return out;
}

// calibration.alpha and file apply only when the new config gives a lens by them (a
// switch to calibrating from a board needs a restart).
bool applies_live(const std::string& key, const Config& next) {
  if (key == "calibration.alpha" || key == "calibration.file")
    return next.calibration.alpha || !next.calibration.file.empty();
  return key == "undistort.policy" || key.starts_with("rails.") || key == "logging.level";
}

}  // namespace

void check_config(const Config& config, const std::string& path) {
  const auto& cal = config.calibration;
  if (cal.file.empty() && cal.board.empty() && !cal.alpha)
    throw Error(path + ": no lens: set [calibration] alpha, file or board");

  const std::string& uri = config.source.uri;
  std::optional<capture::SourceInfo> info;  // of a source that is not a camera
  try {
    const std::string_view scheme = capture::split_source_uri(uri).scheme;
    if (scheme == "v4l2:") {
      capture::parse_v4l2_uri(uri);
    } else if (scheme == "libcamera:") {
      capture::parse_libcamera_uri(uri);
    } else {
      info = capture::open_source(uri)->info();
    }
  } catch (const Error& e) {
    fail(path, "source.uri", uri, e.what());
  }

  if (!cal.file.empty()) {
    calib::Calibration file;
    try {
      file = calib::read_calibration(cal.file);
    } catch (const Error& e) {
      fail(path, "calibration.file", cal.file, e.what());
    }
    if (info) {
      try {
        calib::lens_of(file, info->width, info->height, "the file");  // the lens divcamd would build
      } catch (const Error& e) {
        fail(path, "calibration.file", cal.file, e.what());
      }
    }
  }

  if (!config.publish.group.empty() && getgrnam(config.publish.group.c_str()) == nullptr)
    fail(path, "publish.group", config.publish.group, "no such group on this system");
}

ReloadPlan plan_reload(const Config& running, const Config& next) {
  const auto before = key_values(running);
  const auto after = key_values(next);
  ReloadPlan plan;
  for (std::size_t i = 0; i < before.size(); ++i)
    if (before[i].second != after[i].second)
      (applies_live(before[i].first, next) ? plan.live : plan.restart).push_back(before[i].first);
  return plan;
}

}  // namespace divcam::daemon
