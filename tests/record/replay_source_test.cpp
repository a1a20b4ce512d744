// Replay sources behind capture::open_source: MCAP recordings, videos, images and image
// sequences; looping, frame limits, real-time pacing and the dispatch errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <random>

#include "divcam/capture/frame_source.hpp"
#include "divcam/image/convert.hpp"
#include "divcam/record/foxglove_image.hpp"
#include "divcam/record/recording.hpp"
#include "test_support.hpp"

namespace divcam::capture {
namespace {

using namespace std::chrono_literals;
namespace test = record::test;

constexpr double kImageFps = 30.0;  // open_source: images play as a camera at 30 fps

std::vector<image::Frame> write_recording(const std::filesystem::path& path, int count, std::int64_t period_ns,
                                          std::uint64_t first_sequence = 0) {
  std::mt19937 rng(31);
  std::vector<image::Frame> frames;
  record::RecordingWriter writer(path.string());
  for (int i = 0; i < count; ++i) {
    frames.push_back(test::random_frame(rng, image::PixelFormat::YUYV, 16, 8, 0, first_sequence + i,
                                        500'000'000 + period_ns * i));
    writer.write_frame(frames.back().view(), frames.back().info);
  }
  writer.close();
  return frames;
}

std::vector<image::Frame> read_all(FrameSource& source) {
  std::vector<image::Frame> out;
  image::Frame frame;
  while (source.read(frame, 1000ms) == ReadStatus::frame) out.push_back(frame);
  return out;
}

cv::Mat gradient(int width, int height, int shift) {
  cv::Mat bgr(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      bgr.at<cv::Vec3b>(y, x) = {static_cast<std::uint8_t>(x * 3 + shift), static_cast<std::uint8_t>(y * 3),
                                 static_cast<std::uint8_t>(128 + shift)};
  return bgr;
}

TEST(ReplaySource, McapReplayDeliversTheRecordedFramesThenEnds) {
  const auto path = test::scratch_dir() / "rec.mcap";
  const auto frames = write_recording(path, 12, 40'000'000, 7);
  for (const auto& uri : {path.string(), "file:" + path.string()}) {
    auto source = open_source(uri);
    const auto info = source->info();
    EXPECT_EQ(info.backend, "replay");
    EXPECT_EQ(info.format, image::PixelFormat::YUYV);
    EXPECT_EQ(info.width, 16);
    EXPECT_EQ(info.height, 8);
    EXPECT_NEAR(info.fps, 25.0, 1e-9);
    const auto read = read_all(*source);
    ASSERT_EQ(read.size(), frames.size());
    for (std::size_t i = 0; i < read.size(); ++i) EXPECT_TRUE(test::same_frame(read[i], frames[i]));
    image::Frame frame;
    EXPECT_EQ(source->read(frame, 10ms), ReadStatus::end_of_stream);
    EXPECT_EQ(source->stats().frames, frames.size());
    EXPECT_EQ(source->stats().corrupt, 0u);
  }
}

TEST(ReplaySource, LoopingRepeatsThePixelsWithTimeAndSequenceStillIncreasing) {
  const auto path = test::scratch_dir() / "rec.mcap";
  const auto frames = write_recording(path, 5, 10'000'000);
  SourceOptions options;
  options.loop = true;
  options.max_frames = 17;
  auto source = open_source(path.string(), options);
  const auto read = read_all(*source);
  ASSERT_EQ(read.size(), 17u);
  for (std::size_t i = 0; i < read.size(); ++i) {
    const auto& original = frames[i % frames.size()];
    const auto a = read[i].view().data, b = original.view().data;
    EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin(), b.end())) << "frame " << i;
    EXPECT_EQ(read[i].info.sequence, i);
    EXPECT_EQ(read[i].info.timestamp_ns, 500'000'000 + 10'000'000LL * static_cast<std::int64_t>(i));
  }
  EXPECT_EQ(source->stats().sequence_gaps, 0u);
}

TEST(ReplaySource, RealTimePacingFollowsTheTimestampsAndHonoursTheTimeout) {
  const auto path = test::scratch_dir() / "rec.mcap";
  write_recording(path, 3, 150'000'000);
  SourceOptions options;
  options.real_time = true;
  auto source = open_source(path.string(), options);
  image::Frame frame;
  ASSERT_EQ(source->read(frame, 10ms), ReadStatus::frame);  // the first frame is due at once
  const auto start = std::chrono::steady_clock::now();
  // The next frame is due 150 ms later: a 10 ms wait ends without it.
  EXPECT_EQ(source->read(frame, 10ms), ReadStatus::timeout);
  while (source->read(frame, 1000ms) != ReadStatus::frame) {
  }
  EXPECT_GE(std::chrono::steady_clock::now() - start, 140ms);  // not before it is due
  EXPECT_GE(source->stats().timeouts, 1u);
}

TEST(ReplaySource, ADamagedRecordingReplaysItsIntactFramesAndCountsTheDamage) {
  const auto dir = test::scratch_dir();
  const auto frames = write_recording(dir / "rec.mcap", 10, 10'000'000);
  auto bytes = test::read_bytes(dir / "rec.mcap");
  const auto chunks = record::McapReader((dir / "rec.mcap").string()).summary()->chunk_indexes;
  ASSERT_EQ(chunks.size(), 1u);
  bytes[chunks[0].chunk_start_offset + 9 + 40 + 300] ^= 1;  // inside the third frame
  test::write_bytes(dir / "corrupt.mcap", bytes);
  EXPECT_THROW(open_source((dir / "corrupt.mcap").string()), Error);  // its only chunk is gone
  // Truncation keeps the frames before the cut.
  bytes = test::read_bytes(dir / "rec.mcap");
  // The chunk's prefix and header, four Message records (prefix, header, RawImage fields
  // and pixels), and 10 bytes of the fifth.
  std::size_t cut = chunks[0].chunk_start_offset + 9 + 40 + 10;
  std::vector<std::uint8_t> fields;
  for (int i = 0; i < 4; ++i) {
    record::encode_image_prefix(frames[i].view(), frames[i].info.timestamp_ns, "camera", fields);
    cut += 9 + 22 + fields.size() + frames[i].view().data.size();
  }
  bytes.resize(cut);
  test::write_bytes(dir / "cut.mcap", bytes);
  auto source = open_source((dir / "cut.mcap").string());
  const auto read = read_all(*source);
  ASSERT_EQ(read.size(), 4u);
  for (std::size_t i = 0; i < read.size(); ++i) EXPECT_TRUE(test::same_frame(read[i], frames[i]));
  EXPECT_EQ(source->stats().corrupt, 0u);  // truncation loses no intact frame
}

TEST(ReplaySource, ImageGlobsAndDirectoriesReplayInNameOrder) {
  const auto dir = test::scratch_dir();
  std::filesystem::create_directories(dir / "frames");
  std::vector<cv::Mat> written;
  for (int i = 0; i < 5; ++i) {
    cv::Mat image = gradient(40, 30, 10 * i);
    if (i == 2) cv::cvtColor(image, image, cv::COLOR_BGR2GRAY);  // a grey frame stays GREY
    cv::imwrite((dir / "frames" / ("f" + std::to_string(i) + ".png")).string(), image);
    written.push_back(image);
  }
  test::write_bytes(dir / "frames" / "notes.txt", {'h', 'i'});
  for (const auto& uri : {(dir / "frames" / "*.png").string(), (dir / "frames").string()}) {
    auto source = open_source(uri);
    EXPECT_EQ(source->info().fps, kImageFps);
    const auto read = read_all(*source);
    ASSERT_EQ(read.size(), 5u) << uri;
    for (std::size_t i = 0; i < read.size(); ++i) {
      EXPECT_EQ(read[i].format(), i == 2 ? image::PixelFormat::GREY : image::PixelFormat::BGR24);
      EXPECT_EQ(cv::norm(image::wrap(read[i].view()), written[i], cv::NORM_INF), 0.0) << "PNG is lossless";
      EXPECT_EQ(read[i].info.sequence, i);
    }
  }
}

// 16-bit PNGs reach the pipeline as 8 bits scaled by the depth of their data, rounded:
// 12-bit samples x 16 (as TUM-VI's), full 16-bit, and 12-bit data in the low bits.
TEST(ReplaySource, SixteenBitImagesAreScaledByTheDepthOfTheirData) {
  const auto dir = test::scratch_dir();
  cv::Mat twelve(16, 256, CV_16UC1);  // every 12-bit level once
  for (int i = 0; i < 4096; ++i) twelve.at<std::uint16_t>(i / 256, i % 256) = static_cast<std::uint16_t>(i);
  // The same levels as 12 bits x 16, as 16 bits (the 12 repeated in the low bits), as 12
  // bits in the low bits.
  const std::pair<const char*, cv::Mat> cases[] = {
      {"high12.png", twelve * 16}, {"full16.png", twelve * 16 + twelve / 256}, {"low12.png", twelve}};
  for (const auto& [name, stored] : cases) {
    cv::imwrite((dir / name).string(), stored);
    const auto read = read_all(*open_source((dir / name).string()));
    ASSERT_EQ(read.size(), 1u) << name;
    ASSERT_EQ(read[0].format(), image::PixelFormat::GREY) << name;
    const cv::Mat grey = image::wrap(read[0].view());
    // Each level's exact 8-bit value, rounded (12 bits x 16 fall 1/4096 short of full
    // scale; dropping the low byte would be up to a level off, or black for low12).
    for (int i = 0; i < 4096; ++i)
      ASSERT_NEAR(grey.at<std::uint8_t>(i / 256, i % 256), i * 255.0 / 4095.0, 0.56) << name << " level " << i;
  }
  // Colour too: BGR24 scaled alike.
  cv::Mat bgr;
  cv::merge(std::vector<cv::Mat>{twelve * 16, twelve * 8, twelve * 4}, bgr);
  cv::imwrite((dir / "colour16.png").string(), bgr);
  const auto colour = read_all(*open_source((dir / "colour16.png").string()));
  ASSERT_EQ(colour.size(), 1u);
  EXPECT_EQ(colour[0].format(), image::PixelFormat::BGR24);
  // 65520, 32760, 16380 of 65535.
  EXPECT_EQ(image::wrap(colour[0].view()).at<cv::Vec3b>(15, 255), cv::Vec3b(255, 127, 64));
}

// TUM-VI's fisheye frames: 16-bit PNGs of 12-bit data x 16. Read as 8 bits of the same
// picture: not dark, and white only where the 12-bit level rounds to 255 (4088 and up).
TEST(ReplaySource, RealSixteenBitFramesReadAsTheirPicture) {
  const std::string path = std::string(DIVCAM_REAL_DATA_DIR) + "/tumvi_fisheye_aprilgrid/TUM_VI.png";
  if (!std::filesystem::exists(path))
    GTEST_SKIP() << path << " is not there (configure with -DDIVCAM_REAL_DATA_DIR=...)";
  const cv::Mat raw = cv::imread(path, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(raw.type(), CV_16UC1);
  const auto read = read_all(*open_source(path));
  ASSERT_EQ(read.size(), 1u);
  ASSERT_EQ(read[0].format(), image::PixelFormat::GREY);
  cv::Mat expected;
  raw.convertTo(expected, CV_8U, 255.0 / 65535.0);
  EXPECT_EQ(cv::norm(image::wrap(read[0].view()), expected, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::mean(expected)[0], 40.0);
  EXPECT_EQ(cv::countNonZero(expected == 255), cv::countNonZero(raw >= 4088 * 16));
}

TEST(ReplaySource, ASingleImageIsOneFrameOrLoopsForever) {
  const auto path = test::scratch_dir() / "one.png";
  cv::imwrite(path.string(), gradient(20, 10, 0));
  EXPECT_EQ(read_all(*open_source(path.string())).size(), 1u);
  SourceOptions options;
  options.loop = true;
  options.max_frames = 4;
  const auto read = read_all(*open_source(path.string(), options));
  ASSERT_EQ(read.size(), 4u);
  EXPECT_EQ(read[3].info.sequence, 3u);
  // Each pass adds one whole-ns frame period: 3 x 33333333 ns.
  EXPECT_NEAR(static_cast<double>(read[3].info.timestamp_ns), 3 * 1e9 / kImageFps, 3.0);
}

// A truncated JPEG is refused, not decoded half grey: in a sequence it is skipped and
// counted corrupt like an unreadable image, alone it is an error naming it.
TEST(ReplaySource, ATruncatedJpegIsSkippedInASequenceAndAnErrorAlone) {
  const auto dir = test::scratch_dir();
  std::filesystem::create_directories(dir / "frames");
  for (int i = 0; i < 3; ++i) cv::imwrite((dir / "frames" / ("f" + std::to_string(i) + ".jpg")).string(), gradient(40, 30, 10 * i));
  const auto cut = dir / "frames" / "f1.jpg";
  std::filesystem::resize_file(cut, std::filesystem::file_size(cut) / 2);
  auto source = open_source((dir / "frames").string());
  EXPECT_EQ(read_all(*source).size(), 2u);
  EXPECT_EQ(source->stats().corrupt, 1u);
  try {
    open_source(cut.string());
    ADD_FAILURE() << "a single truncated JPEG opened";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("f1.jpg"), std::string::npos) << e.what();
  }
}

TEST(ReplaySource, VideosReplayThroughVideoCapture) {
  const auto path = test::scratch_dir() / "clip.avi";
  {
    cv::VideoWriter writer(path.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 20.0, {64, 48});
    ASSERT_TRUE(writer.isOpened());
    for (int i = 0; i < 8; ++i) writer.write(gradient(64, 48, 5 * i));
  }
  auto source = open_source(path.string());
  EXPECT_EQ(source->info().format, image::PixelFormat::BGR24);
  EXPECT_EQ(source->info().width, 64);
  EXPECT_NEAR(source->info().fps, 20.0, 1e-6);
  const auto read = read_all(*source);
  ASSERT_EQ(read.size(), 8u);
  for (std::size_t i = 0; i < read.size(); ++i) {
    // MJPEG is lossy: compare the mean difference against the smooth original.
    cv::Mat diff;
    cv::absdiff(image::wrap(read[i].view()), gradient(64, 48, 5 * static_cast<int>(i)), diff);
    EXPECT_LT(cv::mean(diff)[0], 4.0) << "frame " << i;
    EXPECT_EQ(read[i].info.timestamp_ns, static_cast<std::int64_t>(static_cast<double>(i) * 1e9 / 20.0));
  }
}

std::string open_error(const std::string& uri) {
  try {
    open_source(uri);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ReplaySource, UnopenableSourcesAreRefusedWithTheReason) {
  const auto dir = test::scratch_dir();
  EXPECT_NE(open_error("nosuch:thing").find("unknown source scheme 'nosuch:'"), std::string::npos);
  EXPECT_NE(open_error((dir / "missing.mcap").string()).find("does not exist"), std::string::npos);
  EXPECT_NE(open_error((dir / "*.png").string()).find("no image files match"), std::string::npos);
  test::write_bytes(dir / "text.txt", {'n', 'o', 't', ' ', 'v', 'i', 'd', 'e', 'o'});
  EXPECT_NE(open_error((dir / "text.txt").string()).find("cannot open"), std::string::npos);
  test::write_bytes(dir / "fake.mcap", {'n', 'o', 't', ' ', 'm', 'c', 'a', 'p', '!', '!'});
  EXPECT_NE(open_error((dir / "fake.mcap").string()).find("is not an MCAP file"), std::string::npos);
  record::RecordingWriter(dir / "empty.mcap").close();
  EXPECT_NE(open_error((dir / "empty.mcap").string()).find("holds no frame"), std::string::npos);
}

}  // namespace
}  // namespace divcam::capture
