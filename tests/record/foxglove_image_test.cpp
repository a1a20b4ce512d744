// The Foxglove image messages (foxglove_image.hpp): the bytes divcam writes are the
// protobuf encoding of foxglove.RawImage and CompressedImage worked out by hand from the
// wire-format specification; messages in another field order or with unknown fields read
// the same; malformed ones are refused with the reason, and a recording reports them
// naming the channel and schema. (python_interop_test.cpp checks the same messages
// against the protobuf library and Foxglove's generated classes.)
#include "divcam/record/foxglove_image.hpp"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "divcam/core/error.hpp"
#include "divcam/record/recording.hpp"
#include "test_support.hpp"

namespace divcam::record {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes cat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

Bytes text(std::string_view s) { return {s.begin(), s.end()}; }

// google.protobuf.Timestamp{seconds: 1, nanos: 500000000} as field 1 of the image.
const Bytes kTimestamp = {0x0A, 0x08, 0x08, 0x01, 0x10, 0x80, 0xCA, 0xB5, 0xEE, 0x01};

std::string error_of(const Bytes& message, bool compressed = false) {
  try {
    compressed ? decode_compressed_image(message) : decode_raw_image(message);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(FoxgloveImage, RawImageBytesAreTheProtobufEncodingOfItsFields) {
  const Bytes pixels = {1, 2, 0xAA, 3, 4, 0xBB};  // GREY 2x2, stride 3
  const image::FrameView frame{image::PixelFormat::GREY, 2, 2, 3, pixels};
  Bytes prefix;
  encode_image_prefix(frame, 1'500'000'000, "c", prefix);
  const Bytes expected = cat({kTimestamp,
                              {0x3A, 0x01, 'c'},              // 7 frame_id, length-delimited
                              {0x15, 0x02, 0x00, 0x00, 0x00},  // 2 width, fixed32
                              {0x1D, 0x02, 0x00, 0x00, 0x00},  // 3 height, fixed32
                              {0x22, 0x05},
                              text("mono8"),                   // 4 encoding
                              {0x2D, 0x03, 0x00, 0x00, 0x00},  // 5 step, fixed32
                              {0x32, 0x06}});                  // 6 data: tag and length
  EXPECT_EQ(prefix, expected);

  const auto message = cat({prefix, pixels});
  const auto image = decode_raw_image(message);
  EXPECT_EQ(image.view.format, image::PixelFormat::GREY);
  EXPECT_EQ(image.view.width, 2);
  EXPECT_EQ(image.view.height, 2);
  EXPECT_EQ(image.view.stride, 3u);
  EXPECT_TRUE(std::ranges::equal(image.view.data, pixels));
  EXPECT_EQ(image.timestamp_ns, 1'500'000'000);
  EXPECT_FALSE(image.red_blue_swapped);
}

TEST(FoxgloveImage, CompressedImageCarriesTheJpegAndItsSizeComesFromTheFrameHeader) {
  cv::Mat bgr(12, 20, CV_8UC3, cv::Scalar(10, 200, 30));
  Bytes jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", bgr, jpeg));
  ASSERT_TRUE(jpeg.size() >= 128 && jpeg.size() < 16384);  // a two-byte varint length below
  const image::FrameView frame{image::PixelFormat::MJPEG, 20, 12, 0, jpeg};
  Bytes prefix;
  encode_image_prefix(frame, 1'500'000'000, "", prefix);
  EXPECT_EQ(prefix, cat({kTimestamp, {0x22, 0x00}, {0x1A, 0x04}, text("jpeg"),
                         {0x12, static_cast<std::uint8_t>((jpeg.size() & 0x7F) | 0x80),
                          static_cast<std::uint8_t>(jpeg.size() >> 7)}}));
  const Bytes message = cat({prefix, jpeg});  // the decoded view points into it
  const auto image = decode_compressed_image(message);
  EXPECT_EQ(image.view.format, image::PixelFormat::MJPEG);
  EXPECT_EQ(image.view.width, 20);
  EXPECT_EQ(image.view.height, 12);
  EXPECT_TRUE(std::ranges::equal(image.view.data, jpeg));
}

TEST(FoxgloveImage, FieldOrderUnknownFieldsAndOtherNamesOfAnEncodingReadTheSame) {
  const Bytes pixels = {9, 8, 7, 6, 5, 4, 3, 2};  // YUYV 2x2
  // data first, an unknown varint (99) and fixed64 (100) field, width twice (the last
  // counts, as protobuf merges scalars), no timestamp.
  const Bytes message = cat({{0x32, 0x08}, pixels,
                             {0x98, 0x06, 0x2A},
                             {0xA1, 0x06, 1, 2, 3, 4, 5, 6, 7, 8},
                             {0x15, 0x07, 0x00, 0x00, 0x00},
                             {0x15, 0x02, 0x00, 0x00, 0x00},
                             {0x1D, 0x02, 0x00, 0x00, 0x00},
                             {0x2D, 0x04, 0x00, 0x00, 0x00},
                             {0x22, 0x0B}, text("yuv422_yuy2")});
  const auto image = decode_raw_image(message);
  EXPECT_EQ(image.view.format, image::PixelFormat::YUYV);
  EXPECT_EQ(image.view.width, 2);
  EXPECT_EQ(image.view.stride, 4u);
  EXPECT_FALSE(image.timestamp_ns.has_value());
  EXPECT_TRUE(std::ranges::equal(image.view.data, pixels));
}

TEST(FoxgloveImage, WhatFoxgloveHasNoEncodingForStaysDivcamsOwn) {
  const Bytes bytes(4 * 3 * 3 / 2);
  EXPECT_EQ(raw_image_encoding({image::PixelFormat::NV12, 4, 2, 4, bytes}), "nv12");
  EXPECT_EQ(raw_image_encoding({image::PixelFormat::NV12, 4, 3, 4, bytes}), std::nullopt);  // odd height
  EXPECT_EQ(raw_image_encoding({image::PixelFormat::YUV420, 4, 2, 4, bytes}), std::nullopt);
  EXPECT_EQ(raw_image_encoding({image::PixelFormat::MJPEG, 4, 2, 0, bytes}), std::nullopt);
  EXPECT_EQ(raw_image_encoding({image::PixelFormat::UYVY, 4, 2, 8, bytes}), "uyvy");
}

TEST(FoxgloveImage, MalformedMessagesAreRefusedWithTheReason) {
  const Bytes size = {0x15, 0x02, 0x00, 0x00, 0x00, 0x1D, 0x01, 0x00, 0x00, 0x00};  // 2x1
  const auto mono = [&](Bytes data, std::uint8_t step) {
    return cat({size, {0x22, 0x05}, text("mono8"), {0x2D, step, 0x00, 0x00, 0x00, 0x32,
                                                    static_cast<std::uint8_t>(data.size())}, data});
  };
  EXPECT_EQ(error_of(mono({1, 2}, 2)), "");
  EXPECT_NE(error_of(mono({1, 2, 3}, 2)).find("carries 3 bytes; expected 2"), std::string::npos);
  EXPECT_NE(error_of(mono({1}, 1)).find("has stride 1"), std::string::npos);
  EXPECT_NE(error_of(cat({{0x22, 0x06}, text("mono16")})).find("RawImage encoding 'mono16' is not one divcam reads"),
            std::string::npos);
  EXPECT_NE(error_of(cat({{0x10, 0x02}, {0x22, 0x05}, text("mono8")})).find("field width (2) has wire type 0"),
            std::string::npos);
  EXPECT_NE(error_of({0x32, 0x05, 1, 2}).find("claims 5 bytes but the message has 2 left"), std::string::npos);
  EXPECT_NE(error_of({0x15, 0x02}).find("runs past the end"), std::string::npos);
  EXPECT_NE(error_of({0x98, 0x86}).find("varint runs past the end"), std::string::npos);
  EXPECT_NE(error_of(Bytes(12, 0xFF)).find("longer than 10 bytes"), std::string::npos);
  EXPECT_NE(error_of({0x0B, 0x0C}).find("wire type 3"), std::string::npos);  // a group
  EXPECT_NE(error_of({0x00, 0x00}).find("field number 0"), std::string::npos);
  // A timestamp before 1970 or with nanos out of range.
  EXPECT_NE(error_of(cat({{0x0A, 0x06, 0x10, 0x80, 0x94, 0xEB, 0xDC, 0x03}, mono({1, 2}, 2)})).find("outside"),
            std::string::npos);  // nanos = 10^9
  EXPECT_EQ(error_of(cat({{0x0A, 0x02, 0x08, 0x7F}, mono({1, 2}, 2)})), "");
  EXPECT_NE(error_of(cat({{0x0A, 0x0B, 0x08, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x01},
                          mono({1, 2}, 2)}))
                .find("outside"),
            std::string::npos);
  // CompressedImage: another format, or bytes that are no JPEG.
  EXPECT_NE(error_of(cat({{0x1A, 0x03}, text("png"), {0x12, 0x02, 0xFF, 0xD8}}), true)
                .find("format 'png' is not one divcam reads"),
            std::string::npos);
  EXPECT_NE(error_of(cat({{0x1A, 0x04}, text("jpeg"), {0x12, 0x04, 0xFF, 0xD8, 0xFF, 0xD9}}), true)
                .find("not a JPEG with a frame header"),
            std::string::npos);
}

// A recording holding one good RawImage, one that does not decode, and a channel whose
// protobuf schema is no image.
TEST(FoxgloveImage, ARecordingNamesTheChannelAndSchemaOfAFrameItSkips) {
  const auto dir = test::scratch_dir();
  {
    McapWriter writer((dir / "r.mcap").string());
    const auto schema = writer.add_schema("foxglove.RawImage", "protobuf", raw_image_schema());
    const auto channel = writer.add_channel("/cam", "protobuf", schema);
    const Bytes good = cat({{0x15, 0x01, 0, 0, 0, 0x1D, 0x01, 0, 0, 0, 0x2D, 0x01, 0, 0, 0, 0x22, 0x05},
                            text("mono8"), {0x32, 0x01, 0x2A}});
    writer.write_message(channel, 7, 100, 100, good);
    writer.write_message(channel, 8, 200, 200, Bytes{0x32, 0x09});
    writer.close();
  }
  std::vector<ReadProblem> problems;
  RecordingReader reader((dir / "r.mcap").string(), [&](const ReadProblem& p) { problems.push_back(p); });
  image::Frame frame;
  ASSERT_TRUE(reader.next_frame(frame));
  EXPECT_EQ(frame.row(0)[0], 0x2A);
  EXPECT_EQ(frame.info.timestamp_ns, 100);  // no timestamp field: the log time
  EXPECT_EQ(frame.info.sequence, 7u);
  EXPECT_FALSE(reader.next_frame(frame));
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].message.find("channel 0 '/cam' (schema 'foxglove.RawImage', message encoding 'protobuf')"),
            std::string::npos)
      << problems[0].message;
  EXPECT_NE(problems[0].message.find("claims 9 bytes"), std::string::npos) << problems[0].message;

  {
    McapWriter writer((dir / "other.mcap").string());
    const auto schema = writer.add_schema("sensor_msgs.Image", "protobuf", raw_image_schema());
    writer.write_message(writer.add_channel("/ros", "protobuf", schema), 0, 1, 1, Bytes{0x08, 0x01});
    writer.close();
  }
  problems.clear();
  RecordingReader other((dir / "other.mcap").string(), [&](const ReadProblem& p) { problems.push_back(p); });
  EXPECT_FALSE(other.next_frame(frame));
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].kind, ReadProblem::Kind::unsupported);
  EXPECT_NE(problems[0].message.find("has no frame channel divcam reads"), std::string::npos) << problems[0].message;
  EXPECT_NE(problems[0].message.find("'/ros' (schema 'sensor_msgs.Image'"), std::string::npos) << problems[0].message;
}

}  // namespace
}  // namespace divcam::record
