// ROS 2's sensor_msgs/msg/Image and CompressedImage (ros2_image.hpp): the bytes divcam
// writes are the CDR of the message worked out by hand from the XTypes specification's
// alignment rules; big-endian and CDR2 messages read the same; malformed ones are refused
// with the reason. (python_interop_test.cpp checks the same messages against PyPI's
// mcap-ros2-support.)
#include "divcam/record/ros2_image.hpp"

#include <gtest/gtest.h>

#include <random>

#include "divcam/core/error.hpp"
#include "divcam/record/recording.hpp"
#include "test_support.hpp"

namespace divcam::record {
namespace {

using Bytes = std::vector<std::uint8_t>;

// GREY 2x2 with stride 3, stamped 1.5 s, frame_id "c": offsets after the 4-byte
// encapsulation header, each uint32 aligned to 4 from there.
const Bytes kPixels = {1, 2, 0xAA, 3, 4, 0xBB};
const Bytes kGreyPrefix = {
    0x00, 0x01, 0x00, 0x00,                          // encapsulation CDR_LE
    0x01, 0x00, 0x00, 0x00,                          // 0  stamp.sec 1
    0x00, 0x65, 0xCD, 0x1D,                          // 4  stamp.nanosec 500000000
    0x02, 0x00, 0x00, 0x00, 'c',  0x00,              // 8  frame_id: length with the NUL
    0x00, 0x00,                                      // 14 padding
    0x02, 0x00, 0x00, 0x00,                          // 16 height
    0x02, 0x00, 0x00, 0x00,                          // 20 width
    0x06, 0x00, 0x00, 0x00, 'm',  'o',  'n',  'o', '8', 0x00,  // 24 encoding
    0x00,                                            // 34 is_bigendian
    0x00,                                            // 35 padding
    0x03, 0x00, 0x00, 0x00,                          // 36 step
    0x06, 0x00, 0x00, 0x00};                         // 40 data: the count

Bytes with_pixels(Bytes prefix, const Bytes& pixels = kPixels) {
  prefix.insert(prefix.end(), pixels.begin(), pixels.end());
  return prefix;
}

std::string error_of(const Bytes& message) {
  try {
    decode_ros2_image(message);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// The same message with every uint32 big-endian.
Bytes big_endian(Bytes message, std::initializer_list<std::size_t> uint32_offsets) {
  for (const auto at : uint32_offsets) std::reverse(message.begin() + 4 + at, message.begin() + 8 + at);
  return message;
}

TEST(Ros2Image, ImageBytesAreTheCdrOfItsFields) {
  const image::FrameView frame{image::PixelFormat::GREY, 2, 2, 3, kPixels};
  Bytes prefix;
  encode_ros2_image_prefix(frame, 1'500'000'000, "c", prefix);
  EXPECT_EQ(prefix, kGreyPrefix);

  const auto message = with_pixels(prefix);
  for (auto kind : {0x01, 0x07}) {  // CDR_LE and CDR2_LE lay the type out alike
    auto m = message;
    m[1] = static_cast<std::uint8_t>(kind);
    const auto image = decode_ros2_image(m);
    EXPECT_EQ(image.view.format, image::PixelFormat::GREY);
    EXPECT_EQ(image.view.width, 2);
    EXPECT_EQ(image.view.height, 2);
    EXPECT_EQ(image.view.stride, 3u);
    EXPECT_EQ(image.timestamp_ns, 1'500'000'000);
    EXPECT_TRUE(std::ranges::equal(image.view.data, kPixels));
  }
  for (auto kind : {0x00, 0x06}) {  // CDR_BE, CDR2_BE
    auto m = big_endian(message, {0, 4, 8, 16, 20, 24, 36, 40});
    m[1] = static_cast<std::uint8_t>(kind);
    const auto image = decode_ros2_image(m);
    EXPECT_EQ(image.view.width, 2);
    EXPECT_EQ(image.view.stride, 3u);
    EXPECT_EQ(image.timestamp_ns, 1'500'000'000);
  }
}

TEST(Ros2Image, CompressedImageBytesAreTheCdrOfItsFields) {
  // A JPEG's markers up to its frame header (SOF0, 6x4).
  const Bytes jpeg = {0xFF, 0xD8, 0xFF, 0xC0, 0x00, 0x0B, 0x08, 0x00, 0x04, 0x00,
                      0x06, 0x01, 0x01, 0x11, 0x00, 0xFF, 0xD9};
  const image::FrameView frame{image::PixelFormat::MJPEG, 6, 4, 0, jpeg};
  Bytes prefix;
  encode_ros2_image_prefix(frame, 2'000'000'007, "", prefix);
  const Bytes expected = {0x00, 0x01, 0x00, 0x00,                          //
                          0x02, 0x00, 0x00, 0x00,                          // 0  sec 2
                          0x07, 0x00, 0x00, 0x00,                          // 4  nanosec 7
                          0x01, 0x00, 0x00, 0x00, 0x00,                    // 8  frame_id "": the NUL alone
                          0x00, 0x00, 0x00,                                // 13 padding
                          0x05, 0x00, 0x00, 0x00, 'j', 'p', 'e', 'g', 0x00,  // 16 format
                          0x00, 0x00, 0x00,                                // 25 padding
                          0x11, 0x00, 0x00, 0x00};                         // 28 data: the count
  EXPECT_EQ(prefix, expected);
  const auto message = with_pixels(prefix, jpeg);  // the view points into it
  const auto image = decode_ros2_compressed_image(message);
  EXPECT_EQ(image.view.format, image::PixelFormat::MJPEG);
  EXPECT_EQ(image.view.width, 6);
  EXPECT_EQ(image.view.height, 4);
  EXPECT_EQ(image.timestamp_ns, 2'000'000'007);
  EXPECT_TRUE(std::ranges::equal(image.view.data, jpeg));
}

TEST(Ros2Image, EncodingsAreRosNames) {
  std::mt19937 rng(3);
  const std::pair<image::PixelFormat, std::string_view> cases[] = {{image::PixelFormat::GREY, "mono8"},
                                                                   {image::PixelFormat::YUYV, "yuv422_yuy2"},
                                                                   {image::PixelFormat::UYVY, "yuv422"},
                                                                   {image::PixelFormat::BGR24, "bgr8"},
                                                                   {image::PixelFormat::NV12, "nv12"}};
  for (const auto& [format, name] : cases) {
    const auto frame = test::random_frame(rng, format, 6, 4, 2, 0, 0);
    EXPECT_EQ(ros2_image_encoding(frame.view()), name);
  }
  EXPECT_FALSE(ros2_image_encoding(test::random_frame(rng, image::PixelFormat::YUV420, 6, 4, 0, 0, 0).view()));
  EXPECT_FALSE(ros2_image_encoding(test::random_frame(rng, image::PixelFormat::NV12, 6, 3, 0, 0, 0).view()));
}

TEST(Ros2Image, AStampNeverSetIsNoTimestamp) {
  const image::FrameView frame{image::PixelFormat::GREY, 2, 2, 3, kPixels};
  Bytes prefix;
  encode_ros2_image_prefix(frame, 0, "c", prefix);
  EXPECT_FALSE(decode_ros2_image(with_pixels(prefix)).timestamp_ns.has_value());
  EXPECT_THROW(encode_ros2_image_prefix(frame, -1, "c", prefix), Error);
  EXPECT_THROW(encode_ros2_image_prefix(frame, (std::int64_t{1} << 31) * 1'000'000'000, "c", prefix), Error);
}

TEST(Ros2Image, MalformedMessagesAreRefusedWithTheReason) {
  const auto message = with_pixels(kGreyPrefix);
  // Cut anywhere: never a view past the end, always a reason.
  for (std::size_t n = 0; n < message.size(); ++n) {
    const auto reason = error_of(Bytes(message.begin(), message.begin() + static_cast<std::ptrdiff_t>(n)));
    ASSERT_FALSE(reason.empty()) << n;
    EXPECT_NE(reason.find("sensor_msgs/msg/Image"), std::string::npos) << reason;
  }
  EXPECT_NE(error_of(Bytes(message.begin(), message.begin() + 30)).find("truncated"), std::string::npos);

  auto parameter_list = message;
  parameter_list[1] = 0x03;  // PL_CDR_LE
  EXPECT_NE(error_of(parameter_list).find("encapsulation 0x0003"), std::string::npos) << error_of(parameter_list);

  auto mono16 = message;
  std::copy_n("mono16", 5, mono16.begin() + 4 + 28);  // "mono1" in the 5 letters of "mono8"
  EXPECT_NE(error_of(mono16).find("encoding 'mono1' is not one divcam reads"), std::string::npos)
      << error_of(mono16);

  auto narrow_step = message;
  narrow_step[4 + 36] = 1;  // step 1 < width 2 * 1 byte
  EXPECT_NE(error_of(narrow_step).find("stride 1; expected 2"), std::string::npos) << error_of(narrow_step);

  auto long_data = message;
  long_data[4 + 40] = 5;  // 5 bytes where step * height is 6
  long_data.pop_back();
  EXPECT_NE(error_of(long_data).find("carries 5 bytes; expected 6"), std::string::npos) << error_of(long_data);

  auto huge_count = message;
  huge_count[4 + 43] = 0x80;  // a count of 2^31 + 6
  EXPECT_NE(error_of(huge_count).find("truncated"), std::string::npos) << error_of(huge_count);

  auto negative = message;
  negative[4 + 3] = 0x80;  // sec < 0
  EXPECT_NE(error_of(negative).find(" is negative"), std::string::npos) << error_of(negative);
  auto nanosec = message;
  nanosec[4 + 7] = 0x40;  // nanosec >= 10^9 (0x40000000 and up)
  EXPECT_NE(error_of(nanosec).find("is not below 1000000000"), std::string::npos) << error_of(nanosec);
}

TEST(Ros2Image, ARecordingOfRosImagesReadsBack) {
  const auto dir = test::scratch_dir();
  const auto path = dir / "ros2.mcap";
  std::mt19937 rng(5);
  std::vector<image::Frame> frames;
  const Bytes jpeg = {0xFF, 0xD8, 0xFF, 0xC0, 0x00, 0x0B, 0x08, 0x00, 0x04, 0x00,
                      0x06, 0x01, 0x01, 0x11, 0x00, 0xFF, 0xD9};
  {
    RecordingOptions options;
    options.image_schemas = ImageSchemas::ros2;
    RecordingWriter writer(path.string(), options);
    const image::PixelFormat kinds[] = {image::PixelFormat::GREY, image::PixelFormat::YUYV,
                                        image::PixelFormat::UYVY, image::PixelFormat::BGR24,
                                        image::PixelFormat::NV12, image::PixelFormat::YUV420,
                                        image::PixelFormat::MJPEG};
    for (std::uint64_t i = 0; i < 14; ++i) {
      const auto kind = kinds[i % 7];
      image::Frame frame;
      if (kind == image::PixelFormat::MJPEG) {
        frame.assign(kind, 6, 4, 0, jpeg);
        frame.info = {static_cast<std::int64_t>(i) * 40'000'000 + 1, i};
      } else {
        frame = test::random_frame(rng, kind, 6, 4, i % 2 == 0 ? 0 : 2, i, static_cast<std::int64_t>(i) * 40'000'000 + 1);
      }
      writer.write_frame(frame.view(), frame.info);
      frames.push_back(std::move(frame));
    }
    writer.close();
  }
  std::vector<ReadProblem> problems;
  RecordingReader reader(path.string(), [&](const ReadProblem& p) { problems.push_back(p); });
  std::map<std::string, std::string> channels;  // topic: "schema name, schema encoding, message encoding"
  for (const auto& [id, channel] : reader.mcap().channels()) {
    const auto& schema = reader.mcap().schemas().at(channel.schema_id);
    channels[channel.topic] = schema.name + ", " + schema.encoding + ", " + channel.message_encoding;
  }
  EXPECT_EQ(channels["/divcam/frames"], "sensor_msgs/msg/Image, ros2msg, cdr");
  EXPECT_EQ(channels["/divcam/frames/compressed"], "sensor_msgs/msg/CompressedImage, ros2msg, cdr");
  EXPECT_EQ(channels["/divcam/frames/rawframe"], "divcam.RawFrame, x-divcam-rawframe, x-divcam-rawframe");
  image::Frame frame;
  std::size_t i = 0;
  for (; reader.next_frame(frame); ++i) {
    ASSERT_LT(i, frames.size());
    EXPECT_TRUE(test::same_frame(frame, frames[i])) << i << " " << describe_format(frames[i].view());
  }
  EXPECT_EQ(i, frames.size());
  EXPECT_TRUE(problems.empty()) << problems.front().message;
}

}  // namespace
}  // namespace divcam::record
