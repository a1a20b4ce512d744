#include "divcam/daemon/config.hpp"

#include "divcam/board/board_files.hpp"
#include "divcam/core/error.hpp"
#include "divcam/core/toml_reader.hpp"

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
    if (*v != "center" && *v != "fit" && *v != "crop" && v->rfind("scale:", 0) != 0)
      t.fail("policy", "allowed: center, fit, crop, scale:S");
    c.policy = *v;
  }
  if (auto v = t.choice("format", {"GREY", "BGR24", "YUYV", "NV12"})) c.format = *v;
  if (auto v = t.integer_in("threads", 1, 64)) c.threads = static_cast<int>(*v);
}

void read_rails(TomlTable& t, RailsConfig& c) {
  if (auto v = t.boolean("enabled")) c.enabled = *v;
  if (auto v = t.number_in("gauge_m", 0.3, 3.0)) c.gauge_m = *v;
  if (auto v = t.number_in("max_rate_hz", 0.0, 1000.0)) c.max_rate_hz = *v;
  if (auto v = t.choice("pair", {"nearest", "left", "right"})) c.pair = *v;
  if (auto v = t.number_in("roll_deg", -45.0, 45.0)) c.roll_deg = *v;
  if (auto v = t.number_in("track_width", 1e-6, 100.0)) {
    if (!c.roll_deg) t.fail("track_width", "holds only with the roll it was learnt at: set roll_deg too");
    c.track_width = *v;
  }
}

void read_publish(TomlTable& t, PublishConfig& c) {
  if (auto v = t.string("shm_name")) {
    if (v->empty() || v->size() > 200 || v->find('/') != std::string::npos)
      t.fail("shm_name", "allowed: 1 to 200 characters without '/'");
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
    if (mode & 0002) t.fail("mode", "a world-writable segment would let any user corrupt frames");
    c.mode = static_cast<std::uint32_t>(mode);
  }
}

void read_http(TomlTable& t, HttpConfig& c) {
  if (auto v = t.boolean("enabled")) c.enabled = *v;
  if (auto v = t.string("bind")) c.bind = *v;
  if (auto v = t.integer_in("port", 0, 65535)) c.port = static_cast<int>(*v);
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

}  // namespace divcam::daemon
