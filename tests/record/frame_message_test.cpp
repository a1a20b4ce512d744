// The raw-frame message layout (frame_message.hpp): every format round-trips byte for
// byte, and malformed messages are refused with the reason.
#include "divcam/record/frame_message.hpp"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <random>

#include "divcam/image/convert.hpp"
#include "test_support.hpp"

namespace divcam::record {
namespace {

std::vector<std::uint8_t> message_of(const image::Frame& frame) {
  const auto header = encode_frame_header(frame.view(), frame.info);
  const auto data = frame.view().data;
  std::vector<std::uint8_t> out(header.size() + data.size());
  std::copy(header.begin(), header.end(), out.begin());
  std::copy(data.begin(), data.end(), out.begin() + static_cast<std::ptrdiff_t>(header.size()));
  return out;
}

std::string error_of(const std::vector<std::uint8_t>& message) {
  try {
    decode_frame_message(message);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(FrameMessage, EveryUncompressedFormatRoundTripsWithStridePadding) {
  using image::PixelFormat;
  std::mt19937 rng(11);
  for (const auto format : {PixelFormat::GREY, PixelFormat::YUYV, PixelFormat::UYVY, PixelFormat::NV12,
                            PixelFormat::YUV420, PixelFormat::BGR24}) {
    for (int trial = 0; trial < 20; ++trial) {
      const int w = 2 * std::uniform_int_distribution<int>(1, 60)(rng);
      const int h = 2 * std::uniform_int_distribution<int>(1, 40)(rng);
      const auto padding = 2 * std::uniform_int_distribution<std::size_t>(0, 16)(rng);
      const auto ts = std::uniform_int_distribution<std::int64_t>(0, std::int64_t{1} << 62)(rng);
      const auto seq = std::uniform_int_distribution<std::uint64_t>(0, ~0ull)(rng);
      const auto frame = test::random_frame(rng, format, w, h, padding, seq, ts);
      const auto bytes = message_of(frame);
      ASSERT_EQ(bytes.size(), kFrameHeaderBytes + frame.view().data.size());
      const auto decoded = decode_frame_message(bytes);
      EXPECT_EQ(decoded.view.format, format);
      EXPECT_EQ(decoded.view.width, w);
      EXPECT_EQ(decoded.view.height, h);
      EXPECT_EQ(decoded.view.stride, frame.stride());
      EXPECT_EQ(decoded.info.timestamp_ns, ts);
      EXPECT_EQ(decoded.info.sequence, seq);
      ASSERT_TRUE(std::equal(decoded.view.data.begin(), decoded.view.data.end(), frame.view().data.begin(),
                             frame.view().data.end()));
    }
  }
}

TEST(FrameMessage, HeaderFieldsSitAtTheDocumentedOffsets) {
  std::mt19937 rng(1);
  const auto frame = test::random_frame(rng, image::PixelFormat::YUYV, 6, 4, 4, 0x0102030405060708ull, 0x1122334455667788);
  const auto b = message_of(frame);
  EXPECT_EQ(std::string(b.begin(), b.begin() + 4), "YUYV");  // V4L2 fourcc, little-endian
  EXPECT_EQ(b[4], 6);
  EXPECT_EQ(b[8], 4);
  EXPECT_EQ(b[12], 16);  // stride 2*6 + 4
  EXPECT_EQ(b[16], 0x88);
  EXPECT_EQ(b[23], 0x11);
  EXPECT_EQ(b[24], 0x08);
  EXPECT_EQ(b[31], 0x01);
}

TEST(FrameMessage, MjpegCarriesTheJpegUnchanged) {
  cv::Mat bgr(48, 64, CV_8UC3);
  cv::randu(bgr, 0, 255);
  image::Frame frame;
  image::from_mat(bgr, image::PixelFormat::MJPEG, frame);
  frame.info = {42, 7};
  const auto message = message_of(frame);  // the decoded view points into it
  const auto decoded = decode_frame_message(message);
  EXPECT_EQ(decoded.view.format, image::PixelFormat::MJPEG);
  EXPECT_EQ(decoded.view.width, 64);
  ASSERT_TRUE(std::equal(decoded.view.data.begin(), decoded.view.data.end(), frame.view().data.begin(),
                         frame.view().data.end()));
}

TEST(FrameMessage, MalformedMessagesAreRefusedWithTheReason) {
  std::mt19937 rng(5);
  const auto good = message_of(test::random_frame(rng, image::PixelFormat::YUYV, 8, 4, 0, 1, 1));
  EXPECT_NE(error_of({good.begin(), good.begin() + 20}).find("shorter than its 32-byte header"), std::string::npos);
  auto bad_fourcc = good;
  bad_fourcc[0] = 'Q';
  EXPECT_NE(error_of(bad_fourcc).find("pixel format 'QUYV'"), std::string::npos);
  auto zero_width = good;
  zero_width[4] = 0;
  EXPECT_NE(error_of(zero_width).find("size 0x4"), std::string::npos);
  auto odd_width = good;
  odd_width[4] = 7;
  EXPECT_NE(error_of(odd_width).find("odd width 7"), std::string::npos);
  auto small_stride = good;
  small_stride[12] = 8;
  EXPECT_NE(error_of(small_stride).find("has stride 8"), std::string::npos);
  auto short_data = good;
  short_data.pop_back();
  EXPECT_NE(error_of(short_data).find("carries 63 bytes; expected 64"), std::string::npos);
  auto long_data = good;
  long_data.push_back(0);
  EXPECT_NE(error_of(long_data).find("expected 64"), std::string::npos);
  EXPECT_EQ(error_of(good), "");
}

}  // namespace
}  // namespace divcam::record
