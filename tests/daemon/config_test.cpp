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
  EXPECT_DOUBLE_EQ(c.rails.meter.selection.gauge_m, 1.5);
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
min_distance_m = 3.0
max_distance_m = 8
max_roll_deg = 3.5
max_sigma_m = 0.05
max_rate_hz = 12.5
pair = "left"
polarity = "bright"
track_width = 0.51
roll_deg = 0.9
track_gap_frames = 12
sleeper_gap_frames = 5
[publish]
shm_name = "divcam-cam0"
slots = 8
group = "video"
mode = "0600"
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
  EXPECT_DOUBLE_EQ(c.rails.meter.selection.gauge_m, 1.435);
  EXPECT_DOUBLE_EQ(c.rails.meter.selection.min_distance_m, 3.0);
  EXPECT_DOUBLE_EQ(c.rails.meter.selection.max_distance_m, 8.0);
  EXPECT_DOUBLE_EQ(c.rails.meter.selection.max_roll_deg, 3.5);
  EXPECT_DOUBLE_EQ(c.rails.meter.max_sigma_m, 0.05);
  EXPECT_DOUBLE_EQ(c.rails.max_rate_hz, 12.5);
  EXPECT_EQ(c.rails.meter.pair, rails::PairChoice::left);
  EXPECT_EQ(c.rails.meter.ridges.polarity, rails::Polarity::bright);
  EXPECT_EQ(c.rails.meter.roll_deg, 0.9);
  EXPECT_EQ(c.rails.meter.track_width, 0.51);
  EXPECT_EQ(c.rails.meter.track_gap_frames, 12u);
  EXPECT_EQ(c.rails.meter.sleeper_gap_frames, 5u);
  EXPECT_EQ(c.publish.slots, 8);
  EXPECT_EQ(c.publish.group, "video");
  EXPECT_EQ(c.publish.mode, 0600u);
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
  EXPECT_NE(load_error("[rails]\npolarity = \"grey\"\n").find("rails.polarity"), std::string::npos);
}

// The meter's options are refused as the meter refuses them, at their key and line, with
// what is allowed; a pair of keys that disagree names the one out of order.
TEST(DaemonConfig, TheMetersOptionsOutOfRangeNameKeyLineAndTheRule) {
  struct Bad {
    const char* file;
    const char* key;
    const char* rule;
  };
  for (const Bad& bad : {Bad{"[rails]\nmax_roll_deg = 95\n", ":2: key 'rails.max_roll_deg' = 95", "[0, 90]"},
                         Bad{"[rails]\nmax_sigma_m = -0.1\n", ":2: key 'rails.max_sigma_m' = -0.1", ">= 0"},
                         Bad{"[rails]\nroll_deg = 50\n", ":2: key 'rails.roll_deg' = 50", "[-45, 45]"},
                         Bad{"[rails]\ngauge_m = 1.5\nmin_distance_m = 1.2\n", ":3: key 'rails.min_distance_m' = 1.2",
                             "must exceed the gauge"},
                         Bad{"[rails]\nmin_distance_m = 4\nmax_distance_m = 3\n",
                             ":3: key 'rails.max_distance_m' = 3", "must exceed min_distance_m"},
                         Bad{"[rails]\nmax_distance_m = \"far\"\n", "key 'rails.max_distance_m'", "expected a number"}}) {
    const std::string e = load_error(bad.file);
    EXPECT_NE(e.find(bad.key), std::string::npos) << e;
    EXPECT_NE(e.find(bad.rule), std::string::npos) << e;
  }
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

TEST(DaemonConfig, AGroupOrWorldWritableSegmentIsRefused) {
  for (const char* mode : {"0666", "0660", "0602"}) {
    const auto e = load_error(std::string("[publish]\nmode = \"") + mode + "\"\n");
    EXPECT_NE(e.find("no write access for group or others"), std::string::npos) << e;
  }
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
  EXPECT_NE(load_error("[undistort]\npolicy = \"scale:abc\"\n").find(":2: key 'undistort.policy' = 'scale:abc'"),
            std::string::npos);
  EXPECT_NE(load_error("[undistort]\nformat = \"RGB565\"\n").find("GREY, BGR24, YUYV, NV12"),
            std::string::npos);
}

TEST(DaemonConfig, BindMustBeANumericAddress) {
  const auto e = load_error("[http]\nbind = \"not-an-address\"\n");
  EXPECT_NE(e.find(":2: key 'http.bind'"), std::string::npos) << e;
  EXPECT_NE(e.find("numeric IPv4 or IPv6"), std::string::npos) << e;
  EXPECT_EQ(load_config(write_config("v6", "[http]\nbind = \"::1\"\n")).http.bind, "::1");
}

TEST(DaemonConfig, ANonLoopbackBindIsAnExplicitOptIn) {
  for (const char* address : {"0.0.0.0", "192.168.1.20", "::", "::ffff:127.0.0.1"}) {
    const auto e = load_error(std::string("[http]\nbind = \"") + address + "\"\n");
    EXPECT_NE(e.find("key 'http.bind'"), std::string::npos) << address << ": " << e;
    EXPECT_NE(e.find("http.expose = true"), std::string::npos) << address << ": " << e;
  }
  EXPECT_EQ(load_config(write_config("lo", "[http]\nbind = \"127.0.0.2\"\n")).http.bind, "127.0.0.2");
  const Config exposed = load_config(write_config("any", "[http]\nbind = \"0.0.0.0\"\nexpose = true\n"));
  EXPECT_EQ(exposed.http.bind, "0.0.0.0");
  EXPECT_TRUE(exposed.http.expose);
}

TEST(DaemonConfig, TheStreamsRateAndWidthAreBounded) {
  for (const char* bad : {"stream_fps = 0", "stream_fps = 61", "stream_width = -1", "stream_width = 8"}) {
    const auto e = load_error(std::string("[http]\n") + bad + "\n");
    EXPECT_NE(e.find(":2: key 'http.stream_"), std::string::npos) << bad << ": " << e;
  }
  EXPECT_NE(load_error("[http]\nstream_width = 8\n").find("0 (the frames' own width) or 16 to 16384"), std::string::npos);
  const Config c = load_config(write_config("stream", "[http]\nstream_fps = 2.5\nstream_width = 0\nstream_overlay = true\n"));
  EXPECT_EQ(c.http.stream_fps, 2.5);
  EXPECT_EQ(c.http.stream_width, 0);
  EXPECT_TRUE(c.http.stream_overlay);
  EXPECT_FALSE(Config{}.http.stream_overlay) << "the stream shows the frames as they are unless asked";
  EXPECT_NE(load_error("[http]\nstream_overlay = 1\n").find("http.stream_overlay"), std::string::npos);
}

TEST(DaemonConfig, ShmNamesAreOnePlainFileName) {
  for (const char* name : {"..", ".", ".hidden", "a b", "x/y", ""})
    EXPECT_NE(load_error(std::string("[publish]\nshm_name = \"") + name + "\"\n").find("key 'publish.shm_name'"),
              std::string::npos)
        << name;
  EXPECT_EQ(load_config(write_config("shm", "[publish]\nshm_name = \"cam0.v2_a-b\"\n")).publish.shm_name,
            "cam0.v2_a-b");
}

TEST(DaemonConfig, FailAfterIsBounded) {
  EXPECT_DOUBLE_EQ(load_config(write_config("fail", "")).source.fail_after_s, 5.0);
  EXPECT_NE(load_error("[source]\nfail_after_s = 0.0\n").find("key 'source.fail_after_s' = 0"), std::string::npos);
}

// check_config: what --check-config adds to load_config, each with the key and the reason.
std::string check_error(const std::string& text) {
  const auto path = write_config("check", text);
  try {
    check_config(load_config(path), path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(DaemonConfig, CheckNeedsALens) {
  EXPECT_NE(check_error("").find("no lens: set [calibration] alpha, file or board"), std::string::npos);
}

TEST(DaemonConfig, CheckOpensTheSourceOrParsesACameraUri) {
  const std::string lens = "[calibration]\nalpha = -0.2\n";
  const auto unknown = check_error("[source]\nuri = \"nonsense:foo\"\n" + lens);
  EXPECT_NE(unknown.find("key 'source.uri' = 'nonsense:foo': unknown source scheme"), std::string::npos) << unknown;
  EXPECT_NE(check_error("[source]\nuri = \"/no/such/recording.mcap\"\n" + lens).find("key 'source.uri'"),
            std::string::npos);
  const auto option = check_error("[source]\nuri = \"v4l2:/dev/video0?size=big\"\n" + lens);
  EXPECT_NE(option.find("key 'source.uri'"), std::string::npos) << option;
  // A camera is not opened: its URI only has to parse.
  EXPECT_EQ(check_error("[source]\nuri = \"v4l2:/dev/video-not-plugged-in\"\n" + lens), "");
  EXPECT_EQ(check_error("[source]\nuri = \"synth:rails?size=320x240\"\n" + lens), "");
}

TEST(DaemonConfig, CheckReadsTheCalibrationFile) {
  const auto e = check_error("[calibration]\nfile = \"/no/such/calib.toml\"\n");
  EXPECT_NE(e.find("key 'calibration.file' = '/no/such/calib.toml'"), std::string::npos) << e;
}

TEST(DaemonConfig, CheckNeedsThePublishingGroup) {
  const auto e = check_error("[calibration]\nalpha = -0.2\n[publish]\ngroup = \"nosuchgroup\"\n");
  EXPECT_NE(e.find("key 'publish.group' = 'nosuchgroup': no such group"), std::string::npos) << e;
}

TEST(DaemonConfig, AReloadPlanSplitsLiveKeysFromRestartKeys) {
  Config running;
  running.calibration.alpha = -0.2;
  Config next = running;
  next.calibration.alpha = -0.1;
  next.undistort.policy = "fit";
  next.rails.meter.selection.gauge_m = 1.435;
  next.publish.slots = 8;
  next.source.uri = "synth:rails";
  const ReloadPlan plan = plan_reload(running, next);
  EXPECT_EQ(plan.live, (std::vector<std::string>{"calibration.alpha", "undistort.policy", "rails.gauge_m"}));
  EXPECT_EQ(plan.restart, (std::vector<std::string>{"source.uri", "publish.slots"}));
  // Calibrating from a board instead needs a restart.
  Config board = running;
  board.calibration.alpha.reset();
  board.calibration.board = "kalibr:6x6:0.088:0.3";
  EXPECT_EQ(plan_reload(running, board).restart,
            (std::vector<std::string>{"calibration.board", "calibration.alpha"}));
  EXPECT_TRUE(plan_reload(running, running).live.empty());
}

}  // namespace
}  // namespace divcam::daemon
