// Pixel formats against OpenCV's own conversions: a colour image written in each format
// and decoded again comes back within the chroma subsampling's error.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "divcam/core/error.hpp"
#include "divcam/image/convert.hpp"

namespace divcam::image {
namespace {

// A smooth colour image (chroma subsampling loses only high frequencies).
cv::Mat smooth_colour(int width, int height, unsigned seed) {
  cv::Mat small(2, 2, CV_8UC3);
  cv::setRNGSeed(static_cast<int>(seed));
  cv::randu(small, 60, 200);
  cv::Mat image;
  cv::resize(small, image, {width, height}, 0, 0, cv::INTER_LINEAR);
  return image;
}

double max_difference(const cv::Mat& a, const cv::Mat& b) {
  double worst = 0;
  cv::minMaxLoc(cv::abs(a - b) + cv::abs(b - a), nullptr, &worst);
  return worst;
}

// OpenCV's own BGR -> I420 -> BGR round trip: the reference error of 4:2:0 subsampling.
cv::Mat opencv_i420_round_trip(const cv::Mat& bgr) {
  cv::Mat i420, back;
  cv::cvtColor(bgr, i420, cv::COLOR_BGR2YUV_I420);
  cv::cvtColor(i420, back, cv::COLOR_YUV2BGR_I420);
  return back;
}

cv::Mat round_trip(const cv::Mat& bgr, PixelFormat format) {
  Frame frame;
  from_mat(bgr, format, frame);
  EXPECT_EQ(frame.width(), bgr.cols);
  EXPECT_EQ(frame.height(), bgr.rows);
  cv::Mat back;
  to_bgr(frame.view(), back);
  return back;
}

TEST(Convert, Bgr24RoundTripsExactly) {
  const cv::Mat bgr = smooth_colour(64, 48, 3);
  EXPECT_EQ(max_difference(round_trip(bgr, PixelFormat::BGR24), bgr), 0);
}

TEST(Convert, Yuv420AndNv12DecodeAsOpenCvsI420) {
  const cv::Mat bgr = smooth_colour(64, 48, 3);
  const cv::Mat reference = opencv_i420_round_trip(bgr);
  EXPECT_EQ(max_difference(round_trip(bgr, PixelFormat::YUV420), reference), 0);
  EXPECT_EQ(max_difference(round_trip(bgr, PixelFormat::NV12), reference), 0);  // same planes, interleaved
}

TEST(Convert, PackedYuv422LosesNoMoreThan420) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const cv::Mat bgr = smooth_colour(64, 48, seed);
    const double reference = max_difference(opencv_i420_round_trip(bgr), bgr);
    EXPECT_LE(max_difference(round_trip(bgr, PixelFormat::YUYV), bgr), reference + 1) << seed;
    EXPECT_LE(max_difference(round_trip(bgr, PixelFormat::UYVY), bgr), reference + 1) << seed;
  }
}

TEST(Convert, YuyvLumaIsTheLimitedRangeLumaOpenCvComputes) {
  const cv::Mat bgr = smooth_colour(64, 48, 5);
  Frame frame;
  from_mat(bgr, PixelFormat::YUYV, frame);
  cv::Mat luma;
  to_grey(frame.view(), luma);
  cv::Mat i420;
  cv::cvtColor(bgr, i420, cv::COLOR_BGR2YUV_I420);  // OpenCV's BT.601 limited range
  EXPECT_LE(max_difference(luma, i420.rowRange(0, 48)), 2);  // rounding of the two formulas
}

TEST(Convert, GreyIsCopiedExactly) {
  cv::Mat grey(10, 12, CV_8UC1);
  cv::randu(grey, 0, 256);
  Frame frame;
  from_mat(grey, PixelFormat::GREY, frame);
  cv::Mat back;
  to_grey(frame.view(), back);
  EXPECT_EQ(max_difference(back, grey), 0);
}

TEST(Convert, CorruptJpegIsAClearError) {
  const std::vector<std::uint8_t> garbage{0xFF, 0xD8, 0x00, 0x01, 0x02, 0xFF, 0xD9};
  Frame frame;
  frame.assign(PixelFormat::MJPEG, 64, 48, 0, garbage);
  cv::Mat out;
  try {
    to_bgr(frame.view(), out);
    FAIL() << "a corrupt JPEG decoded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt MJPEG"), std::string::npos);
  }
}

TEST(Convert, ShortBuffersAndBadStridesAreRefused) {
  std::vector<std::uint8_t> bytes(100);
  const FrameView short_frame{PixelFormat::YUYV, 64, 48, 128, bytes};
  cv::Mat out;
  EXPECT_THROW(to_bgr(short_frame, out), Error);
  const FrameView narrow{PixelFormat::BGR24, 64, 1, 10, bytes};
  EXPECT_THROW(to_bgr(narrow, out), Error);
}

TEST(PixelFormat, FourccAndNamesRoundTrip) {
  for (auto f : {PixelFormat::GREY, PixelFormat::YUYV, PixelFormat::UYVY, PixelFormat::NV12,
                 PixelFormat::YUV420, PixelFormat::BGR24, PixelFormat::MJPEG}) {
    EXPECT_EQ(from_fourcc(fourcc(f)), f);
    EXPECT_EQ(parse_pixel_format(name(f)), f);
  }
  EXPECT_EQ(fourcc(PixelFormat::YUYV), 0x56595559u);  // v4l2_fourcc('Y','U','Y','V')
  EXPECT_FALSE(parse_pixel_format("RGB565").has_value());
}

}  // namespace
}  // namespace divcam::image
