// Encoded images from outside: the declared size is checked against the pixel limit
// before decoding, and a truncated JPEG is refused instead of decoded half grey.
#include "divcam/image/decode.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "divcam/core/error.hpp"
#include "divcam/image/convert.hpp"

namespace divcam::image {
namespace {

std::uint32_t crc32(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

void put_be32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(v >> shift));
}

void put_chunk(std::vector<std::uint8_t>& out, const char* type, const std::vector<std::uint8_t>& data) {
  put_be32(out, static_cast<std::uint32_t>(data.size()));
  const std::size_t start = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), data.begin(), data.end());
  put_be32(out, crc32(out.data() + start, out.size() - start));
}

// A valid 57-byte PNG header (correct CRCs) declaring width x height 8-bit grey pixels,
// with no image data: a decoder that trusts it allocates width x height bytes first.
std::vector<std::uint8_t> png_declaring(std::uint32_t width, std::uint32_t height) {
  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::vector<std::uint8_t> ihdr;
  put_be32(ihdr, width);
  put_be32(ihdr, height);
  ihdr.insert(ihdr.end(), {8, 0, 0, 0, 0});  // 8 bits, grey, deflate, adaptive filter, no interlace
  put_chunk(png, "IHDR", ihdr);
  put_chunk(png, "IEND", {});
  return png;
}

std::vector<std::uint8_t> encode(const char* ext, int width, int height) {
  cv::Mat image(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) image.at<cv::Vec3b>(y, x) = cv::Vec3b(x * 3 % 256, y * 5 % 256, (x + y) % 256);
  std::vector<std::uint8_t> bytes;
  EXPECT_TRUE(cv::imencode(ext, image, bytes));
  return bytes;
}

std::string message_of(const std::vector<std::uint8_t>& bytes, int flags = cv::IMREAD_UNCHANGED) {
  try {
    decode_image(bytes, flags, "test.img");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(DecodeImage, TheHeadersSizeIsRead) {
  const auto png = encode(".png", 64, 48);
  const auto jpeg = encode(".jpg", 64, 48);
  ASSERT_TRUE(encoded_size(png));
  EXPECT_STREQ(encoded_size(png)->format, "PNG");
  EXPECT_EQ(encoded_size(png)->width, 64u);
  EXPECT_EQ(encoded_size(png)->height, 48u);
  ASSERT_TRUE(encoded_size(jpeg));
  EXPECT_STREQ(encoded_size(jpeg)->format, "JPEG");
  EXPECT_EQ(encoded_size(jpeg)->width, 64u);
  EXPECT_EQ(encoded_size(jpeg)->height, 48u);
  EXPECT_FALSE(encoded_size(std::vector<std::uint8_t>{'B', 'M', 0, 0}));
  EXPECT_EQ(decode_image(png, cv::IMREAD_UNCHANGED, "p").size(), cv::Size(64, 48));
  EXPECT_EQ(decode_image(jpeg, cv::IMREAD_UNCHANGED, "j").size(), cv::Size(64, 48));
}

// 20000 x 20000 is within OpenCV's own limits (16384 is not the PNG decoder's cap, its
// pixel limit is 2^30), so without the check the decoder would allocate 400 MB for 57 bytes.
TEST(DecodeImage, AHeaderDeclaringMorePixelsThanTheLimitIsRefusedBeforeDecoding) {
  const auto png = png_declaring(20000, 20000);
  ASSERT_LT(png.size(), 100u);
  const auto message = message_of(png);
  EXPECT_NE(message.find("20000x20000"), std::string::npos) << message;
  EXPECT_NE(message.find("limit of " + std::to_string(kDefaultMaxImagePixels)), std::string::npos) << message;
  EXPECT_NE(message.find("test.img"), std::string::npos) << message;
}

TEST(DecodeImage, ThePixelLimitIsConfigurable) {
  const auto png = encode(".png", 64, 48);
  ::setenv("DIVCAM_MAX_IMAGE_PIXELS", "3000", 1);
  const auto message = message_of(png);
  ::setenv("DIVCAM_MAX_IMAGE_PIXELS", "3072", 1);
  const bool exact_fits = decode_image(png, cv::IMREAD_UNCHANGED, "p").cols == 64;
  ::setenv("DIVCAM_MAX_IMAGE_PIXELS", "lots", 1);
  const auto bad = message_of(png);
  ::unsetenv("DIVCAM_MAX_IMAGE_PIXELS");
  EXPECT_NE(message.find("64x48 = 3072 pixels, more than the limit of 3000"), std::string::npos) << message;
  EXPECT_TRUE(exact_fits);
  EXPECT_NE(bad.find("DIVCAM_MAX_IMAGE_PIXELS must be a positive whole number"), std::string::npos) << bad;
}

TEST(DecodeImage, ATruncatedJpegIsRefused) {
  auto jpeg = encode(".jpg", 64, 48);
  auto padded = jpeg;
  padded.insert(padded.end(), 100, 0);  // drivers pad MJPEG buffers with zeros after EOI
  EXPECT_EQ(decode_image(padded, cv::IMREAD_COLOR, "padded").cols, 64);
  jpeg.resize(jpeg.size() * 2 / 3);
  const auto message = message_of(jpeg);
  EXPECT_NE(message.find("does not end with EOI (FF D9): truncated"), std::string::npos) << message;
  // The same bytes as an MJPEG frame: corrupt, as a frame that does not decode.
  cv::Mat bgr;
  try {
    to_bgr({PixelFormat::MJPEG, 64, 48, 0, jpeg}, bgr);
    ADD_FAILURE() << "a truncated MJPEG frame was decoded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt MJPEG frame"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
}

TEST(DecodeImage, GarbageAndMissingFilesAreErrors) {
  EXPECT_THROW(decode_image(std::vector<std::uint8_t>{1, 2, 3}, cv::IMREAD_COLOR, "g"), Error);
  EXPECT_THROW(decode_image(std::vector<std::uint8_t>{}, cv::IMREAD_COLOR, "e"), Error);
  EXPECT_THROW(read_image("/nonexistent/x.png", cv::IMREAD_COLOR), Error);
}

}  // namespace
}  // namespace divcam::image
