// `divcam shm-dump` as a consumer process: one JSON object per frame with the frame's
// sequence, gap, timestamps and measurement, PNGs with --save, errors on a timeout.
#include <opencv2/imgcodecs.hpp>

#include <cstddef>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "../support.hpp"

namespace divcam::shm::test {
namespace {

TEST(ShmDump, PrintsEveryFrameAsJsonAndSavesItsPixels) {
  TestSegment segment("dump");
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("divcam-shm-dump-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  Producer p = Producer::create(segment.name(), grey_config(8, 64, 16));
  publish_pattern(p);
  Command dump({DIVCAM_TOOL, "shm-dump", segment.name(), "--frames", "4", "--json", "--save",
                dir.string(), "--timeout", "10"});
  for (std::uint64_t s = 1; s <= 4; ++s) {
    if (s > 1) publish_pattern(p);
    const nlohmann::json line = nlohmann::json::parse(dump.line());  // lock-step
    EXPECT_EQ(line["sequence"], s);
    EXPECT_EQ(line["missed"], 0);
    EXPECT_EQ(line["epoch"], p.epoch());
    EXPECT_EQ(line["format"], "GREY");
    EXPECT_EQ(line["width"], 64);
    EXPECT_EQ(line["distance_m"].get<double>(), pattern_measurement(s).distance_m);
    EXPECT_EQ(line["sigma_m"].get<double>(), pattern_measurement(s).sigma_m);
    EXPECT_EQ(line["alpha"].get<double>(), pattern_alpha(s));
    const divcam_shm_geometry g = pattern_geometry(s);
    EXPECT_EQ(line["geometry"]["pixels_per_unit"].get<double>(), g.pixels_per_unit);
    EXPECT_EQ(line["geometry"]["principal_x"].get<double>(), g.principal_x);
    EXPECT_EQ(line["geometry"]["principal_y"].get<double>(), g.principal_y);
    EXPECT_EQ(line["geometry"]["source_height"], g.source_height);
    EXPECT_EQ(line["capture_ns"], pattern_capture_ns(s));
    EXPECT_EQ(line["rails"].size(), s % 5);
    EXPECT_GE(line["read_ns"].get<std::int64_t>(), line["publish_ns"].get<std::int64_t>());
    EXPECT_GE(line["latency_ms"].get<double>(), 0.0);
  }
  EXPECT_EQ(dump.wait(), 0);
  for (std::uint64_t s = 1; s <= 4; ++s) {
    const auto png = dir / ("frame-" + std::to_string(p.epoch()) + "-" + std::to_string(s) + ".png");
    const cv::Mat image = cv::imread(png.string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(image.empty()) << png;
    ASSERT_EQ(image.type(), CV_8UC1);
    ASSERT_EQ(image.cols, 64);
    ASSERT_EQ(image.rows, 16);
    ASSERT_TRUE(image.isContinuous());
    EXPECT_EQ(pattern_errors(image.data, image.total(), s), 0u) << png;
  }
  std::filesystem::remove_all(dir);
}

TEST(ShmDump, ATimeoutIsAnErrorThatSaysWhy) {
  TestSegment segment("dump-timeout");
  {
    Command absent({DIVCAM_TOOL, "shm-dump", segment.name(), "--timeout", "0.05"}, true);
    const std::string message = absent.line();
    EXPECT_NE(message.find("does not exist"), std::string::npos) << message;
    EXPECT_EQ(absent.wait(), 1);
  }
  Producer p = Producer::create(segment.name(), grey_config(2, 16, 4));
  Command idle({DIVCAM_TOOL, "shm-dump", segment.name(), "--timeout", "0.05"}, true);
  const std::string message = idle.line();
  EXPECT_NE(message.find("no frame from /" + segment.name()), std::string::npos) << message;
  EXPECT_NE(message.find("producer alive"), std::string::npos) << message;
  EXPECT_EQ(idle.wait(), 1);
}

// A segment whose only frames stay half-written, and one whose pixel capacity of
// 2^64 - 255 wraps a layout sum that is not checked for overflow: `shm-dump --timeout 1`
// ends in time with the reason for both, rather than spinning or running off the mapping.
TEST(ShmDump, AStuckOrCraftedSegmentEndsWithAnError) {
  TestSegment stuck("dump-stuck");
  ASSERT_TRUE(write_stuck_segment(stuck.name(), 2, 1, 1));
  Command dump({DIVCAM_TOOL, "shm-dump", stuck.name(), "--timeout", "1"}, true);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(dump.wait_for(10s), 1) << "still running after 10 s";
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
  const std::string message = dump.line();
  EXPECT_NE(message.find("no frame from /" + stuck.name() + " within 1"), std::string::npos)
      << message;

  TestSegment wrapping("dump-wrap");
  divcam_shm_header w = crafted_header(2, 64);
  w.pixel_capacity = ~std::uint64_t{0} - 254;
  ASSERT_TRUE(write_segment(wrapping.name(), w, w.segment_size,
                            {{offsetof(divcam_shm_header, head_sequence), 1}}));
  Command crafted({DIVCAM_TOOL, "shm-dump", wrapping.name(), "--timeout", "1"}, true);
  EXPECT_EQ(crafted.wait_for(10s), 1);
  const std::string refusal = crafted.line();
  EXPECT_NE(refusal.find("pixel capacity of 18446744073709551361 bytes exceeds"), std::string::npos)
      << refusal;
}

}  // namespace
}  // namespace divcam::shm::test
