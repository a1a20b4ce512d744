// divcamd's config: defaults, every section read, and errors that name file, line, key.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "divcam/core/error.hpp"
#include "divcam/daemon/config.hpp"

namespace divcam::daemon {
namespace {

// ctest runs each test in a process of its own, several at once: every file is named
// for its process and its call, so that no two tests write the same one.
std::string write_config(const std::string& name, const std::string& text) {
  static int calls = 0;
  const auto path = std::filesystem::temp_directory_path() /
                    ("divcam_cfg_" + name + "_" + std::to_string(getpid()) + "_" + std::to_string(++calls) + ".toml");
  std::ofstream(path) << text;
  return path.string();
}

std::string load_error(const std::string& text) {
  const auto path = write_config("bad", text);
  try {
    load_config(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(DaemonConfig, EmptyFileGivesTheDemoDefaults) {
  const Config c = load_config(write_config("empty", ""));
  EXPECT_EQ(c.source.uri, "synth:demo");
  EXPECT_DOUBLE_EQ(c.rails.gauge_m, 1.5);
  EXPECT_EQ(c.publish.mode, 0640u);
  EXPECT_EQ(c.http.bind, "127.0.0.1");
}

TEST(DaemonConfig, ReadsEverySection) {
  const Config c = load_config(write_config("full", R"(
[source]
uri = "v4l2:/dev/video0"
max_frames = 100
lossless = true
queue_frames = 6
[calibration]
file = "/etc/divcam/cam0-calib.toml"
[undistort]
policy = "scale:0.8"
format = "BGR24"
threads = 2
[rails]
gauge_m = 1.435
max_rate_hz = 12.5
pair = "left"
track_width = 0.51
roll_deg = 0.9
[publish]
shm_name = "divcam-cam0"
slots = 8
group = "video"
mode = "0660"
[http]
port = 9000
[logging]
level = "debug"
)"));
  EXPECT_EQ(c.source.uri, "v4l2:/dev/video0");
  EXPECT_EQ(c.source.max_frames, 100u);
  EXPECT_TRUE(c.source.lossless);
  EXPECT_EQ(c.source.queue_frames, 6);
  EXPECT_EQ(c.calibration.file, "/etc/divcam/cam0-calib.toml");
  EXPECT_EQ(c.undistort.policy, "scale:0.8");
  EXPECT_EQ(c.undistort.format, "BGR24");
  EXPECT_EQ(c.undistort.threads, 2);
  EXPECT_DOUBLE_EQ(c.rails.gauge_m, 1.435);
  EXPECT_DOUBLE_EQ(c.rails.max_rate_hz, 12.5);
  EXPECT_EQ(c.rails.pair, "left");
  EXPECT_EQ(c.rails.roll_deg, 0.9);
  EXPECT_EQ(c.rails.track_width, 0.51);
  EXPECT_EQ(c.publish.slots, 8);
  EXPECT_EQ(c.publish.group, "video");
  EXPECT_EQ(c.publish.mode, 0660u);
  EXPECT_EQ(c.http.port, 9000);
  EXPECT_EQ(c.logging.level, "debug");
}

TEST(DaemonConfig, UnknownKeyNamesFileLineAndKey) {
  const auto e = load_error("[rails]\nenabled = true\ngauge = 1.5\n");
  EXPECT_NE(e.find(":3: unknown key 'rails.gauge'"), std::string::npos) << e;
}

TEST(DaemonConfig, ATrackWidthNeedsItsRoll) {
  const auto e = load_error("[rails]\ntrack_width = 0.5\n");
  EXPECT_NE(e.find("rails.track_width"), std::string::npos) << e;
  EXPECT_NE(e.find("set roll_deg too"), std::string::npos) << e;
  EXPECT_NE(load_error("[rails]\npair = \"middle\"\n").find("rails.pair"), std::string::npos);
}

TEST(DaemonConfig, UnknownSectionIsAnError) {
  const auto e = load_error("[railz]\ngauge_m = 1.5\n");
  EXPECT_NE(e.find("unknown key 'railz'"), std::string::npos) << e;
}

TEST(DaemonConfig, OutOfRangeValueSaysWhatIsAllowed) {
  const auto e = load_error("[publish]\nslots = 1000\n");
  EXPECT_NE(e.find(":2: key 'publish.slots' = 1000: allowed: 2 to 64"), std::string::npos) << e;
  const auto queue = load_error("[source]\nqueue_frames = 0\n");
  EXPECT_NE(queue.find(":2: key 'source.queue_frames' = 0: allowed: 1 to 64"), std::string::npos) << queue;
  const auto rate = load_error("[rails]\nmax_rate_hz = -1.0\n");
  EXPECT_NE(rate.find(":2: key 'rails.max_rate_hz' = -1"), std::string::npos) << rate;
}

TEST(DaemonConfig, WorldWritableSegmentIsRefused) {
  const auto e = load_error("[publish]\nmode = \"0666\"\n");
  EXPECT_NE(e.find("world-writable"), std::string::npos) << e;
  EXPECT_NE(load_error("[publish]\nmode = \"rw\"\n").find("octal"), std::string::npos);
  // The producer writes the segment: the owner needs read and write.
  EXPECT_NE(load_error("[publish]\nmode = \"0440\"\n").find("read and write"), std::string::npos);
}

TEST(DaemonConfig, ConflictingCalibrationSourcesAreRefused) {
  const auto e = load_error("[calibration]\nalpha = -0.2\nfile = \"c.toml\"\n");
  EXPECT_NE(e.find("only one of file, board or alpha"), std::string::npos) << e;
}

TEST(DaemonConfig, ABadBoardSpecFailsAtLoad) {
  const auto e = load_error("[calibration]\nboard = \"kalibr:6x:0.088:0.3\"\n");
  EXPECT_NE(e.find(":2: key 'calibration.board'"), std::string::npos) << e;
}

TEST(DaemonConfig, BadPolicyAndFormatListTheChoices) {
  EXPECT_NE(load_error("[undistort]\npolicy = \"wide\"\n").find("center, fit, crop, scale:S"),
            std::string::npos);
  EXPECT_NE(load_error("[undistort]\nformat = \"RGB565\"\n").find("GREY, BGR24, YUYV, NV12"),
            std::string::npos);
}

}  // namespace
}  // namespace divcam::daemon
