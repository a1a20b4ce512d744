// MJPEG completeness (SOI/EOI) and decoding: every cut of a real JPEG is caught, padding
// after EOI is allowed, garbage between intact markers fails to decode.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "v4l2/v4l2_mjpeg.hpp"
#include "divcam/image/convert.hpp"

namespace divcam::capture {
namespace {

std::vector<std::uint8_t> jpeg_of(int width, int height, std::uint32_t seed) {
  cv::Mat bgr(height, width, CV_8UC3);
  cv::randu(bgr, cv::Scalar::all(0), cv::Scalar::all(255));
  cv::GaussianBlur(bgr, bgr, {5, 5}, 0);
  bgr += cv::Scalar(seed % 50, 0, 0);
  image::Frame frame;
  image::from_mat(bgr, image::PixelFormat::MJPEG, frame);
  return {frame.bytes().begin(), frame.bytes().end()};
}

TEST(Mjpeg, IntactFramesPassAndDecodeToTheStreamSize) {
  std::mt19937 random(1);
  for (int trial = 0; trial < 20; ++trial) {
    const int w = 8 + 2 * static_cast<int>(random() % 40), h = 8 + 2 * static_cast<int>(random() % 30);
    auto jpeg = jpeg_of(w, h, random());
    EXPECT_FALSE(mjpeg_marker_problem(jpeg));
    jpeg.resize(jpeg.size() + random() % 100, 0);  // UVC pads to its payload size
    EXPECT_FALSE(mjpeg_marker_problem(jpeg));
    cv::Mat scratch;
    image::Frame out;
    EXPECT_FALSE(decode_mjpeg_frame(jpeg, w, h, scratch, out));
    EXPECT_EQ(out.format(), image::PixelFormat::BGR24);
    EXPECT_EQ(out.width(), w);
    EXPECT_EQ(out.height(), h);
    const auto wrong_size = decode_mjpeg_frame(jpeg, w + 2, h, scratch, out);
    ASSERT_TRUE(wrong_size);
    EXPECT_NE(wrong_size->find("in a " + std::to_string(w + 2) + "x"), std::string::npos);
  }
}

TEST(Mjpeg, EveryTruncationIsCaught) {
  const auto jpeg = jpeg_of(32, 24, 3);
  for (std::size_t cut = 0; cut < jpeg.size(); ++cut) {
    const std::span<const std::uint8_t> head(jpeg.data(), cut);
    // A cut that happens to end on FF D9 inside the data would pass; JPEG stuffs every
    // FF in entropy data with 00, so only the real EOI ends with FF D9.
    EXPECT_TRUE(mjpeg_marker_problem(head)) << "cut at " << cut << " of " << jpeg.size();
  }
}

TEST(Mjpeg, MissingSoiAndGarbageBetweenMarkersAreCorrupt) {
  auto jpeg = jpeg_of(32, 24, 4);
  auto no_soi = jpeg;
  no_soi[1] = 0x00;
  ASSERT_TRUE(mjpeg_marker_problem(no_soi));
  EXPECT_NE(mjpeg_marker_problem(no_soi)->find("SOI"), std::string::npos);
  std::mt19937 random(5);
  for (std::size_t i = 2; i + 2 < jpeg.size(); ++i) jpeg[i] = static_cast<std::uint8_t>(random() % 0xFF);
  EXPECT_FALSE(mjpeg_marker_problem(jpeg)) << "the markers alone cannot tell";
  cv::Mat scratch;
  image::Frame out;
  EXPECT_TRUE(decode_mjpeg_frame(jpeg, 32, 24, scratch, out)) << "decoding can";
}

}  // namespace
}  // namespace divcam::capture
