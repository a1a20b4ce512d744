// Interoperability with independent packages from PyPI, in both directions
// (python/tests/mcap_interop.py): `mcap`, `mcap-protobuf-support` with
// `foxglove-schemas-protobuf`, and `mcap-ros2-support`, which decode divcam's Foxglove and
// ROS 2 image frames and write the frames of another tool. The packages live in the repository's .venv-test, which
// scripts/install-deps creates; without it these tests fail, they never skip.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>

#include "divcam/image/convert.hpp"
#include "divcam/record/recording.hpp"
#include "divcam/record/recording_info.hpp"
#include "test_support.hpp"

namespace divcam::record {
namespace {

const std::filesystem::path kPython = std::filesystem::path(DIVCAM_SOURCE_DIR) / ".venv-test" / "bin" / "python";
const std::filesystem::path kScript = std::filesystem::path(DIVCAM_SOURCE_DIR) / "python" / "tests" / "mcap_interop.py";

// Runs the interop script; returns its exit status, stdout and stderr in `output`.
int run_script(const std::string& arguments, std::string& output, const std::filesystem::path& dir) {
  const auto out = dir / "script.out";
  const std::string command = "'" + kPython.string() + "' '" + kScript.string() + "' " + arguments + " > '" +
                              out.string() + "' 2>&1";
  const int status = std::system(command.c_str());
  const auto bytes = test::read_bytes(out);
  output.assign(bytes.begin(), bytes.end());
  return status;
}

class PythonInterop : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(kPython))
      FAIL() << kPython << " is missing: run scripts/install-deps, which creates .venv-test with the PyPI "
                           "`mcap` package this test checks divcam's files against";
  }
};

std::string hex(std::span<const std::uint8_t> bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  for (const auto b : bytes) {
    out += kDigits[b >> 4];
    out += kDigits[b & 15];
  }
  return out;
}

std::vector<std::uint8_t> jpeg_of(const cv::Mat& bgr) {
  std::vector<std::uint8_t> jpeg;
  EXPECT_TRUE(cv::imencode(".jpg", bgr, jpeg));
  return jpeg;
}

// A log time in 2023, as the realtime clock gives.
constexpr std::uint64_t kRealtime = 1'700'000'000'000'000'000;

// What divcam writes frames as with each RecordingOptions::image_schemas: the
// uncompressed and the compressed frames' schema names, the encodings of the
// uncompressed ones.
struct WrittenSchemas {
  ImageSchemas schemas;
  std::string raw, compressed;
  std::map<image::PixelFormat, std::string> encodings;
};

const WrittenSchemas kWrittenSchemas[] = {
    {ImageSchemas::foxglove,
     "foxglove.RawImage",
     "foxglove.CompressedImage",
     {{image::PixelFormat::GREY, "mono8"},
      {image::PixelFormat::YUYV, "yuyv"},
      {image::PixelFormat::UYVY, "uyvy"},
      {image::PixelFormat::NV12, "nv12"},
      {image::PixelFormat::BGR24, "bgr8"}}},
    {ImageSchemas::ros2,
     "sensor_msgs/msg/Image",
     "sensor_msgs/msg/CompressedImage",
     {{image::PixelFormat::GREY, "mono8"},
      {image::PixelFormat::YUYV, "yuv422_yuy2"},
      {image::PixelFormat::UYVY, "yuv422"},
      {image::PixelFormat::NV12, "nv12"},
      {image::PixelFormat::BGR24, "bgr8"}}}};

TEST_F(PythonInterop, ThePythonPackagesDecodeDivcamFramesAsFoxgloveAndRos2Images) {
  for (const auto& written : kWrittenSchemas) {
  SCOPED_TRACE(written.raw);
  const auto dir = test::scratch_dir();
  const auto path = dir / "divcam.mcap";
  std::mt19937 rng(12);
  std::vector<image::Frame> frames;
  {
    RecordingOptions options;
    options.image_schemas = written.schemas;
    options.mcap.chunk_size = 5000;  // several chunks, some with many frames
    RecordingWriter writer(path.string(), options);
    const auto channel = writer.add_json_channel("/divcam/track_distance", {{"title", "divcam.TrackDistance"},
                                                                           {"type", "object"}});
    writer.write_calibration({{"alpha", "-0.2"}});
    const image::PixelFormat kinds[] = {image::PixelFormat::GREY,  image::PixelFormat::YUYV,
                                        image::PixelFormat::UYVY,  image::PixelFormat::NV12,
                                        image::PixelFormat::BGR24, image::PixelFormat::YUV420,
                                        image::PixelFormat::MJPEG};
    for (int i = 0; i < 28; ++i) {
      const auto kind = kinds[i % 7];
      // Sequences beyond 32 bits; times beyond one second, so the Timestamp has both fields.
      const std::uint64_t sequence = (std::uint64_t{1} << 32) + i;
      const std::int64_t time = 1'000'000'000LL * (i / 7) + 33'000'001LL * i;
      image::Frame frame;
      if (kind == image::PixelFormat::MJPEG) {
        cv::Mat bgr(10, 24, CV_8UC3);
        cv::randu(bgr, 0, 255);
        const auto jpeg = jpeg_of(bgr);
        frame.assign(image::PixelFormat::MJPEG, 24, 10, 0, jpeg);
        frame.info = {time, sequence};
      } else {
        frame = test::random_frame(rng, kind, 24, 10, i % 2 == 0 ? 0 : 4, sequence, time);
      }
      writer.write_frame(frame.view(), frame.info, kRealtime + static_cast<std::uint64_t>(time));
      frames.push_back(std::move(frame));
      writer.write_json(channel, kRealtime + static_cast<std::uint64_t>(time), {{"distance_m", 4.5}});
    }
    writer.close();
  }
  std::string output;
  ASSERT_EQ(run_script("read '" + path.string() + "' --frames 28", output, dir), 0) << output;
  const auto summary = nlohmann::json::parse(output);
  EXPECT_EQ(summary["json_messages"].size(), 28u);
  EXPECT_EQ(summary["metadata"]["divcam.calibration"]["alpha"], "-0.2");
  ASSERT_EQ(summary["frames"].size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto& got = summary["frames"][i];
    const auto view = frames[i].view();
    SCOPED_TRACE("frame " + std::to_string(i) + ", " + describe_format(view));
    EXPECT_EQ(got["timestamp_ns"], frames[i].info.timestamp_ns);  // the capture time in the message
    EXPECT_EQ(got["log_time"], kRealtime + static_cast<std::uint64_t>(frames[i].info.timestamp_ns));
    EXPECT_EQ(got["publish_time"], got["log_time"]);
    EXPECT_EQ(got["sequence"], frames[i].info.sequence & 0xFFFFFFFFu);
    EXPECT_EQ(got["data"], hex(view.data));
    if (view.format == image::PixelFormat::MJPEG) {
      EXPECT_EQ(got["topic"], "/divcam/frames/compressed");
      EXPECT_EQ(got["schema"], written.compressed);
      EXPECT_EQ(got["format"], "jpeg");
      EXPECT_EQ(got["frame_id"], "camera");
    } else if (view.format == image::PixelFormat::YUV420) {  // no Foxglove encoding: divcam's own
      EXPECT_EQ(got["topic"], "/divcam/frames/rawframe");
      EXPECT_EQ(got["schema"], "divcam.RawFrame");
      EXPECT_EQ(got["fourcc"], "YU12");
      EXPECT_EQ(got["frame_sequence"], frames[i].info.sequence);
      EXPECT_EQ(got["step"], view.stride);
    } else {
      EXPECT_EQ(got["topic"], "/divcam/frames");
      EXPECT_EQ(got["schema"], written.raw);
      EXPECT_EQ(got["encoding"], written.encodings.at(view.format));
      EXPECT_EQ(got["width"], view.width);
      EXPECT_EQ(got["height"], view.height);
      EXPECT_EQ(got["step"], view.stride);
      EXPECT_EQ(got["frame_id"], "camera");
    }
  }
}
}

// Runs the divcam tool; returns its exit status and its stdout in `output`.
int run_divcam(const std::string& arguments, std::string& output, const std::filesystem::path& dir) {
  const auto out = dir / "divcam.out";
  const auto tool = std::filesystem::path(DIVCAM_BINARY_DIR) / "bin" / "divcam";
  const int status = std::system(("'" + tool.string() + "' " + arguments + " > '" + out.string() + "'").c_str());
  const auto bytes = test::read_bytes(out);
  output.assign(bytes.begin(), bytes.end());
  return status;
}

std::int64_t now_ns(clockid_t clock) {
  timespec t{};
  clock_gettime(clock, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

// The tool end to end: `divcam record` of an image decodes with the PyPI packages as a
// RawImage of the image's pixels; of the synthetic camera (a live source), with log times
// on the realtime clock and capture times on the monotonic clock of the recording's span.
TEST_F(PythonInterop, ARecordingOfTheToolDecodesAsRawImagesOnTheRealtimeTimeline) {
  const auto dir = test::scratch_dir();
  cv::Mat grey(10, 14, CV_8UC1);
  cv::randu(grey, 0, 255);
  ASSERT_TRUE(cv::imwrite((dir / "g.png").string(), grey));
  std::string output;
  ASSERT_EQ(run_divcam("record '" + (dir / "g.png").string() + "' -o '" + (dir / "g.mcap").string() + "'", output, dir),
            0);
  ASSERT_EQ(run_script("read '" + (dir / "g.mcap").string() + "' --frames 1", output, dir), 0) << output;
  const auto image = nlohmann::json::parse(output)["frames"][0];
  EXPECT_EQ(image["schema"], "foxglove.RawImage");
  EXPECT_EQ(image["width"], 14);
  EXPECT_EQ(image["height"], 10);
  if (image["encoding"] == "mono8") {
    EXPECT_EQ(image["step"], 14);
    EXPECT_EQ(image["data"], hex({grey.data, grey.total()}));
  } else {  // an image replays as BGR24: three equal channels
    ASSERT_EQ(image["encoding"], "bgr8");
    cv::Mat bgr;
    cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
    EXPECT_EQ(image["step"], 42);
    EXPECT_EQ(image["data"], hex({bgr.data, bgr.total() * 3}));
  }

  const std::int64_t realtime_before = now_ns(CLOCK_REALTIME), monotonic_before = now_ns(CLOCK_MONOTONIC);
  ASSERT_EQ(run_divcam("record synth:rails --frames 3 -o '" + (dir / "s.mcap").string() + "'", output, dir), 0);
  const std::int64_t realtime_after = now_ns(CLOCK_REALTIME), monotonic_after = now_ns(CLOCK_MONOTONIC);
  ASSERT_EQ(run_script("read '" + (dir / "s.mcap").string() + "' --frames 3", output, dir), 0) << output;
  const nlohmann::json decoded = nlohmann::json::parse(output);  // outlives the loop over its frames
  for (const auto& frame : decoded["frames"]) {
    EXPECT_EQ(frame["schema"], "foxglove.RawImage");
    const auto log_time = frame["log_time"].get<std::int64_t>();
    const auto capture = frame["timestamp_ns"].get<std::int64_t>();
    EXPECT_TRUE(log_time >= realtime_before && log_time <= realtime_after) << log_time;
    EXPECT_TRUE(capture >= monotonic_before && capture <= monotonic_after) << capture;
    // Both clocks ran alike over the recording (no step in between): the same instant.
    EXPECT_NEAR(static_cast<double>(log_time - realtime_before), static_cast<double>(capture - monotonic_before), 5e6);
  }
  // A recording of that recording (a replay): logged from when it is made, spaced as the
  // capture times, which stay.
  const auto first = nlohmann::json::parse(output)["frames"];
  const std::int64_t again = now_ns(CLOCK_REALTIME);
  ASSERT_EQ(run_divcam("record '" + (dir / "s.mcap").string() + "' -o '" + (dir / "r.mcap").string() + "'", output,
                       dir),
            0);
  ASSERT_EQ(run_script("read '" + (dir / "r.mcap").string() + "' --frames 3", output, dir), 0) << output;
  const auto second = nlohmann::json::parse(output)["frames"];
  ASSERT_EQ(second.size(), 3u);
  EXPECT_GE(second[0]["log_time"].get<std::int64_t>(), again);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(second[i]["timestamp_ns"], first[i]["timestamp_ns"]);
    EXPECT_EQ(second[i]["log_time"].get<std::int64_t>() - second[0]["log_time"].get<std::int64_t>(),
              first[i]["timestamp_ns"].get<std::int64_t>() - first[0]["timestamp_ns"].get<std::int64_t>());
  }
}

// `divcam record --calibration`: the lens decodes with the PyPI packages as a
// foxglove.CameraCalibration of the frames' size, K the pinhole camera of Eq. 2 (f = c
// half diagonals, the principal point at the distortion center, pixel centers at
// integers), D the rational polynomial `divcam export --format ros` fits, held from the
// first frame on.
TEST_F(PythonInterop, TheLensOfARecordingDecodesAsAFoxgloveCameraCalibration) {
  const auto dir = test::scratch_dir();
  std::string output;
  ASSERT_EQ(run_divcam("synth rails --alpha -0.2 -o '" + (dir / "r.png").string() + "'", output, dir), 0);
  const cv::Mat image = cv::imread((dir / "r.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(image.empty());
  const auto calibration = [&](int width, int height) {
    return "format = \"divcam-calibration\"\nversion = 1\n[image]\nwidth = " + std::to_string(width) +
           "\nheight = " + std::to_string(height) +
           "\n[lens]\nmodel = \"division\"\nalpha = -0.2\nalpha_sigma = 0.001\nc = 1.2\nalpha_hat = -0.288\n"
           "center_px = [3.0, -2.0]\n[fit]\nlines = 10\npoints = 1000\nframes = 1\nrms_px = 0.1\n"
           "p95_px = 0.2\ncoverage = 0.5\n";
  };
  const auto toml = calibration(image.cols, image.rows);
  test::write_bytes(dir / "c.toml", {toml.begin(), toml.end()});
  ASSERT_EQ(run_divcam("record '" + (dir / "r.png").string() + "' --calibration '" + (dir / "c.toml").string() +
                           "' -o '" + (dir / "r.mcap").string() + "'",
                       output, dir),
            0);
  ASSERT_EQ(run_divcam("export '" + (dir / "c.toml").string() + "' --format ros --json -o '" +
                           (dir / "c.yaml").string() + "'",
                       output, dir),
            0);
  const auto exported = nlohmann::json::parse(output);
  ASSERT_EQ(run_script("read '" + (dir / "r.mcap").string() + "' --frames 1", output, dir), 0) << output;
  const auto decoded = nlohmann::json::parse(output);
  ASSERT_EQ(decoded["calibrations"].size(), 1u) << output;
  const auto& got = decoded["calibrations"][0];
  EXPECT_EQ(got["topic"], "/divcam/camera_info");
  EXPECT_EQ(got["frame_id"], "camera");
  EXPECT_EQ(got["width"], image.cols);
  EXPECT_EQ(got["height"], image.rows);
  EXPECT_EQ(got["timestamp_ns"], decoded["frames"][0]["timestamp_ns"]);
  EXPECT_EQ(got["log_time"], decoded["frames"][0]["log_time"]);
  const double f = 1.2 * std::hypot(image.cols, image.rows) / 2;
  const double cx = (image.cols - 1) / 2.0 + 3.0, cy = (image.rows - 1) / 2.0 - 2.0;
  const std::vector<double> k = got["K"];
  const std::vector<double> expected_k = {f, 0, cx, 0, f, cy, 0, 0, 1};
  ASSERT_EQ(k.size(), 9u);
  for (std::size_t i = 0; i < 9; ++i) EXPECT_NEAR(k[i], expected_k[i], 1e-9 * f) << i;
  EXPECT_EQ(got["P"], nlohmann::json({k[0], 0.0, k[2], 0.0, 0.0, k[4], k[5], 0.0, 0.0, 0.0, 1.0, 0.0}));
  EXPECT_EQ(got["R"], nlohmann::json({1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}));
  EXPECT_EQ(got["distortion_model"], "rational_polynomial");
  EXPECT_EQ(got["D"], exported["distortion_coefficients"]);
  EXPECT_EQ(got["D"].size(), 8u);

  // A calibration of another frame size holds for no frame of the recording: no channel.
  const auto other = calibration(image.cols * 2, image.rows * 2);
  test::write_bytes(dir / "other.toml", {other.begin(), other.end()});
  ASSERT_EQ(run_divcam("record '" + (dir / "r.png").string() + "' --calibration '" +
                           (dir / "other.toml").string() + "' -o '" + (dir / "o.mcap").string() + "' 2>/dev/null",
                       output, dir),
            0);
  ASSERT_EQ(run_script("read '" + (dir / "o.mcap").string() + "' --frames 1", output, dir), 0) << output;
  EXPECT_TRUE(nlohmann::json::parse(output)["calibrations"].empty());
}

// `divcam measure --record`: the frames measured and, on /divcam/track_distance, one JSON
// message per frame that the PyPI `jsonschema` validates against the channel's schema
// (mcap_interop.py checks every JSON message so), holding what --json prints.
TEST_F(PythonInterop, AMeasurementRecordingHoldsEachFrameAndItsDistanceAsJson) {
  const auto dir = test::scratch_dir();
  std::string output;
  ASSERT_EQ(run_divcam("record synth:rails --frames 3 -o '" + (dir / "s.mcap").string() + "'", output, dir), 0);
  const std::int64_t before = now_ns(CLOCK_REALTIME);
  ASSERT_EQ(run_divcam("measure '" + (dir / "s.mcap").string() + "' --alpha 0 --json --record '" +
                           (dir / "m.mcap").string() + "'",
                       output, dir),
            0);
  const std::int64_t after = now_ns(CLOCK_REALTIME);
  std::istringstream lines(output);
  std::vector<nlohmann::json> printed;
  for (std::string line; std::getline(lines, line);) printed.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(printed.size(), 3u) << output;
  ASSERT_EQ(run_script("read '" + (dir / "m.mcap").string() + "' --frames 3", output, dir), 0) << output;
  const auto decoded = nlohmann::json::parse(output);
  const auto& messages = decoded["json_messages"];
  const auto& frames = decoded["frames"];
  ASSERT_EQ(messages.size(), 3u);
  ASSERT_EQ(frames.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    SCOPED_TRACE(k);
    const auto& m = messages[k];
    EXPECT_EQ(m["topic"], "/divcam/track_distance");
    EXPECT_EQ(m["schema"], "divcam.TrackDistance");
    const auto t_ns = printed[k]["t_ns"].get<std::int64_t>();
    EXPECT_EQ(m["message"]["timestamp"]["sec"], t_ns / 1'000'000'000);
    EXPECT_EQ(m["message"]["timestamp"]["nsec"], t_ns % 1'000'000'000);
    for (const char* key : {"frame", "ok", "flags", "track_distance_m", "sigma_m", "filtered_distance_m", "q", "tracked"})
      EXPECT_EQ(m["message"][key], printed[k][key]) << key;
    EXPECT_TRUE(printed[k]["ok"].get<bool>());
    EXPECT_NEAR(m["message"]["track_distance_m"].get<double>(), 4.5, 0.05);  // the synthetic scene's truth
    // The frame measured: grey, at the same capture and log time.
    EXPECT_EQ(frames[k]["encoding"], "mono8");
    EXPECT_EQ(frames[k]["timestamp_ns"], t_ns);
    EXPECT_EQ(frames[k]["log_time"], m["log_time"]);
    // The realtime clock from when the first frame was recorded, spaced as the capture times.
    const auto log_time = m["log_time"].get<std::int64_t>();
    EXPECT_EQ(log_time - messages[0]["log_time"].get<std::int64_t>(), t_ns - printed[0]["t_ns"].get<std::int64_t>());
    if (k == 0) {
      EXPECT_TRUE(log_time >= before && log_time <= after) << log_time;
    }
  }
}

// The file of `mcap_interop.py write-images` without --bgr; `jpeg` is its CompressedImage,
// `image_schema` the schema name of its RawImage or sensor_msgs/msg/Image frames.
void check_images_file(const std::filesystem::path& path, const std::vector<std::uint8_t>& jpeg,
                       const std::string& image_schema) {
  std::vector<ReadProblem> problems;
  RecordingReader reader(path.string(), [&](const ReadProblem& p) { problems.push_back(p); });
  image::Frame frame;
  std::vector<image::Frame> read;
  while (reader.next_frame(frame)) read.push_back(frame);
  ASSERT_EQ(read.size(), 5u);
  for (std::size_t k = 0; k < read.size(); ++k) {
    EXPECT_EQ(read[k].info.timestamp_ns, 5'000'000'000LL + 40'000'000LL * static_cast<std::int64_t>(k)) << k;
    EXPECT_EQ(read[k].info.sequence, k);  // the writer left every sequence 0: counted up
  }
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(read[i].format(), image::PixelFormat::GREY);
    ASSERT_EQ(read[i].width(), 16);
    ASSERT_EQ(read[i].height(), 8);
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 16; ++x) ASSERT_EQ(read[i].row(y)[x], (7 * i + x + 3 * y) % 256);
  }
  // rgb8 arrives as BGR24: R = 10 x, G = 20 y, B = 99, in divcam's B, G, R order.
  ASSERT_EQ(read[3].format(), image::PixelFormat::BGR24);
  EXPECT_EQ(read[3].stride(), 8u);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x) {
      const std::uint8_t* p = read[3].row(y) + 3 * x;
      EXPECT_EQ(p[0], 99);
      EXPECT_EQ(p[1], 20 * y);
      EXPECT_EQ(p[2], 10 * x);
    }
  ASSERT_EQ(read[4].format(), image::PixelFormat::MJPEG);
  EXPECT_EQ(read[4].width(), 32);
  EXPECT_EQ(read[4].height(), 24);
  EXPECT_TRUE(std::ranges::equal(read[4].view().data, jpeg));
  // The depth image's encoding is named, with its channel and schema; nothing else is wrong.
  ASSERT_EQ(problems.size(), 1u);
  for (const auto& part : {std::string("'/camera/depth'"), image_schema, std::string("'mono16'")})
    EXPECT_NE(problems[0].message.find(part), std::string::npos) << problems[0].message;

  const auto info = inspect_recording(path.string());
  EXPECT_EQ(info.frames, 6u);  // the summary counts the depth channel's message too
}

// The image schemas another tool writes: `mcap_interop.py write-images --schemas` and
// the schema name of their uncompressed frames.
const std::pair<std::string, std::string> kImageSchemas[] = {{"foxglove", "foxglove.RawImage"},
                                                              {"ros2", "sensor_msgs/msg/Image"}};

TEST_F(PythonInterop, DivcamReadsFoxgloveAndRos2ImagesAnotherToolWrote) {
  const auto dir = test::scratch_dir();
  const auto path = dir / "images.mcap";
  cv::Mat bgr(24, 32, CV_8UC3);
  cv::randu(bgr, 0, 255);
  const auto jpeg = jpeg_of(bgr);
  test::write_bytes(dir / "j.jpg", jpeg);
  for (const auto& [schemas, image_schema] : kImageSchemas)
    for (const std::string compression : {"none", "zstd", "lz4"}) {
      SCOPED_TRACE(schemas + ", " + compression);
      std::string output;
      ASSERT_EQ(run_script("write-images '" + path.string() + "' --schemas " + schemas + " --jpeg '" +
                               (dir / "j.jpg").string() + "' --compression " + compression,
                           output, dir),
                0)
          << output;
      check_images_file(path, jpeg, image_schema);
    }
}

TEST_F(PythonInterop, DivcamMeasuresRailFramesAnotherToolWrote) {
  const auto dir = test::scratch_dir();
  std::string output;
  ASSERT_EQ(run_divcam("synth rails --alpha -0.2 --distance 4.5 -o '" + (dir / "r.png").string() + "'", output, dir),
            0);
  const cv::Mat bgr = cv::imread((dir / "r.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(bgr.empty());
  ASSERT_TRUE(bgr.isContinuous());
  test::write_bytes(dir / "r.bgr", {bgr.data, bgr.data + bgr.total() * 3});
  test::write_bytes(dir / "r.jpg", jpeg_of(bgr));

  ASSERT_EQ(run_divcam("measure '" + (dir / "r.png").string() + "' --alpha -0.2 --json", output, dir), 0);
  const auto png = nlohmann::json::parse(output);
  ASSERT_TRUE(png["ok"]) << output;
  EXPECT_NEAR(png["track_distance_m"].get<double>(), 4.5, 0.05);
  for (const auto& [schemas, image_schema] : kImageSchemas) {
    SCOPED_TRACE(schemas);
    const auto path = dir / (schemas + ".mcap");
    ASSERT_EQ(run_script("write-images '" + path.string() + "' --schemas " + schemas + " --bgr '" +
                             (dir / "r.bgr").string() + "' --size " + std::to_string(bgr.cols) + "x" +
                             std::to_string(bgr.rows) + " --count 3 --jpeg '" + (dir / "r.jpg").string() +
                             "' --compression zstd",
                         output, dir),
              0)
        << output;
    ASSERT_EQ(run_divcam("measure '" + path.string() + "' --alpha -0.2 --json", output, dir), 0);
    std::istringstream lines(output);
    std::vector<nlohmann::json> measured;
    for (std::string line; std::getline(lines, line);) measured.push_back(nlohmann::json::parse(line));
    ASSERT_EQ(measured.size(), 4u) << output;  // three bgr8 frames and the JPEG; the depth image is skipped
    for (std::size_t k = 0; k < measured.size(); ++k) {
      ASSERT_TRUE(measured[k]["ok"]) << k;
      // The same pixels as the PNG: the first frame, searched in full as the PNG was, gives
      // its distance; the next two are tracked (their bands ask half the gradient, so the
      // fit takes a few more points) and give it within a millimetre.
      if (k == 0)
        EXPECT_DOUBLE_EQ(measured[k]["track_distance_m"].get<double>(), png["track_distance_m"].get<double>());
      else if (k < 3)
        EXPECT_NEAR(measured[k]["track_distance_m"].get<double>(), png["track_distance_m"].get<double>(), 1e-3) << k;
      else
        EXPECT_NEAR(measured[k]["track_distance_m"].get<double>(), 4.5, 0.05);
    }
  }
}

// The divcam.RawFrame file of `mcap_interop.py write`, as an older divcam wrote it.
void check_python_rawframe_file(const std::filesystem::path& path) {
  std::vector<ReadProblem> problems;
  RecordingReader reader(path.string(), [&](const ReadProblem& p) { problems.push_back(p); });
  ASSERT_TRUE(reader.mcap().summary().has_value());
  image::Frame frame;
  int i = 0;
  for (; reader.next_frame(frame); ++i) {
    EXPECT_EQ(frame.info.sequence, 40u + i);
    EXPECT_EQ(frame.info.timestamp_ns, 1'000'000 + 2'000'000 * i);
    ASSERT_EQ(frame.format(), image::PixelFormat::GREY);
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 16; ++x) ASSERT_EQ(frame.row(y)[x], (7 * i + x + 3 * y) % 256);
  }
  EXPECT_EQ(i, 7);
  EXPECT_TRUE(reader.mcap().reached_data_end());
  EXPECT_TRUE(problems.empty()) << problems.front().message;  // chunk, data and summary CRCs all match

  const auto info = inspect_recording(path.string());
  EXPECT_TRUE(info.from_summary);
  EXPECT_EQ(info.frames, 7u);
  EXPECT_EQ(info.messages, 14u);
  EXPECT_DOUBLE_EQ(info.duration_seconds(), 0.012);
  ASSERT_EQ(info.metadata.size(), 1u);
  EXPECT_EQ(info.metadata[0].entries.at("alpha"), "-0.1");
}

TEST_F(PythonInterop, DivcamReadsAFileThePythonPackageWroteUncompressedOrWithZstdOrLz4Chunks) {
  const auto dir = test::scratch_dir();
  for (const std::string compression : {"none", "zstd", "lz4"}) {
    SCOPED_TRACE(compression);
    const auto path = dir / (compression + ".mcap");
    std::string output;
    ASSERT_EQ(run_script("write '" + path.string() + "' --compression " + compression, output, dir), 0) << output;
    check_python_rawframe_file(path);
    if (compression == "none") continue;
    // A changed byte in the middle of a compressed chunk: that chunk is skipped, named by
    // its offset, and the other chunks' frames still come.
    auto bytes = test::read_bytes(path);
    const auto chunks = McapReader(bytes, "c.mcap").summary()->chunk_indexes;
    ASSERT_GE(chunks.size(), 3u);
    const auto& second = chunks[1];
    bytes[second.chunk_start_offset + second.chunk_length - second.compressed_size / 2] ^= 0x5A;
    std::vector<ReadProblem> problems;
    RecordingReader reader(std::move(bytes), "c.mcap", [&](const ReadProblem& p) { problems.push_back(p); });
    image::Frame frame;
    int frames = 0;
    while (reader.next_frame(frame)) ++frames;
    EXPECT_GT(frames, 0);
    EXPECT_LT(frames, 7);
    ASSERT_FALSE(problems.empty());
    EXPECT_EQ(problems.front().offset, second.chunk_start_offset) << problems.front().message;
    EXPECT_EQ(problems.front().kind, ReadProblem::Kind::corrupt);
  }
}

TEST_F(PythonInterop, AnotherChunkCompressionIsReportedAsUnsupportedNotMisread) {
  const auto dir = test::scratch_dir();
  std::string output;
  ASSERT_EQ(run_script("write '" + (dir / "zstd.mcap").string() + "' --compression zstd", output, dir), 0) << output;
  // "zstd" becomes "zstx" in every Chunk and Chunk Index (the summary's CRC then fails too).
  auto bytes = test::read_bytes(dir / "zstd.mcap");
  const std::string_view name = "zstd";
  int renamed = 0;
  for (auto at = bytes.begin(); (at = std::search(at, bytes.end(), name.begin(), name.end())) != bytes.end(); ++renamed)
    at[3] = 'x';
  ASSERT_GT(renamed, 2);
  std::vector<ReadProblem> problems;
  RecordingReader reader(std::move(bytes), "zstx.mcap", [&](const ReadProblem& p) { problems.push_back(p); });
  image::Frame frame;
  EXPECT_FALSE(reader.next_frame(frame));
  const auto unsupported = std::find_if(problems.begin(), problems.end(), [](const ReadProblem& p) {
    return p.kind == ReadProblem::Kind::unsupported && p.message.find("compressed with 'zstx'") != std::string::npos;
  });
  ASSERT_NE(unsupported, problems.end()) << problems.size() << " problems";
}

}  // namespace
}  // namespace divcam::record
