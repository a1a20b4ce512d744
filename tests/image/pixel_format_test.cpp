// The pixel format table: every format's name and V4L2 code map back to it, the lists
// that help texts, errors and docs show hold every format once, and the sizes and the
// even-width rule follow each format's layout.
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <iterator>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>
#include <string>

#include "divcam/core/error.hpp"
#include "divcam/image/pixel_format.hpp"

namespace divcam::image {
namespace {

TEST(PixelFormat, NamesAndCodesRoundTrip) {
  ASSERT_EQ(pixel_formats().size(), 7u);
  std::set<std::string> names;
  for (const PixelFormat f : pixel_formats()) {
    const std::string text(name(f));
    names.insert(text);
    EXPECT_EQ(parse_pixel_format(text), f) << text;
    std::string lower = text;
    for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    EXPECT_EQ(parse_pixel_format(lower), f) << lower;
    EXPECT_EQ(from_fourcc(fourcc(f)), f) << text;
  }
  EXPECT_EQ(names.size(), pixel_formats().size());  // no name twice
  EXPECT_EQ(parse_pixel_format("RGB565"), std::nullopt);
  EXPECT_EQ(from_fourcc(0), std::nullopt);
}

TEST(PixelFormat, ListsNameEveryFormatOnce) {
  EXPECT_EQ(format_names(), "GREY, YUYV, UYVY, NV12, YUV420, BGR24, MJPEG");
  EXPECT_EQ(fourcc_names(), "GREY, YUYV, UYVY, NV12, YU12, BGR3, MJPG");
  const PixelFormat some[] = {PixelFormat::NV12, PixelFormat::GREY};
  EXPECT_EQ(format_names(some), "NV12, GREY");
}

// Sizes as the V4L2 pixel-format pages define them, and OpenCV's own buffer for 4:2:0
// (cv::COLOR_BGR2YUV_I420 makes the Y plane and both chroma planes as one Mat).
TEST(PixelFormat, SizesFollowTheLayoutOfEachFormat) {
  const std::size_t w = 640, h = 480;
  EXPECT_EQ(frame_bytes(PixelFormat::GREY, 640, 480, min_stride(PixelFormat::GREY, 640)), w * h);
  EXPECT_EQ(frame_bytes(PixelFormat::BGR24, 640, 480, min_stride(PixelFormat::BGR24, 640)), 3 * w * h);
  for (const PixelFormat packed : {PixelFormat::YUYV, PixelFormat::UYVY}) {  // Y0 U Y1 V: 2 bytes a pixel
    EXPECT_EQ(min_stride(packed, 640), 2 * w);
    EXPECT_EQ(frame_bytes(packed, 640, 480, 2 * w + 64), (2 * w + 64) * h) << "padded rows";
  }
  cv::Mat i420;
  cv::cvtColor(cv::Mat(480, 640, CV_8UC3, cv::Scalar(10, 20, 30)), i420, cv::COLOR_BGR2YUV_I420);
  for (const PixelFormat planar : {PixelFormat::NV12, PixelFormat::YUV420}) {
    EXPECT_EQ(min_stride(planar, 640), w);
    EXPECT_EQ(frame_bytes(planar, 640, 480, w), i420.total() * i420.elemSize()) << name(planar);
    EXPECT_EQ(frame_bytes(planar, 4, 3, 4), 4u * 3 + 4 * 2) << "an odd height rounds the chroma rows up";
  }
  EXPECT_EQ(min_stride(PixelFormat::MJPEG, 640), 0u);
  EXPECT_THROW(frame_bytes(PixelFormat::MJPEG, 640, 480, 0), Error);
  EXPECT_TRUE(is_compressed(PixelFormat::MJPEG));
}

TEST(PixelFormat, ChromaSharedByPixelPairsNeedsAnEvenWidth) {
  for (const PixelFormat f : pixel_formats()) {
    const bool rows = f == PixelFormat::NV12 || f == PixelFormat::YUV420;
    const bool pairs = f == PixelFormat::YUYV || f == PixelFormat::UYVY || rows;
    EXPECT_EQ(needs_even_width(f), pairs) << name(f);
    EXPECT_EQ(needs_even_height(f), rows) << name(f);
    EXPECT_EQ(is_compressed(f), f == PixelFormat::MJPEG) << name(f);
  }
}

// docs/capture.md lists the URI's format names; it must list the table's, every one.
TEST(PixelFormat, TheCaptureDocsListEveryFormat) {
  std::ifstream file(std::string(DIVCAM_SOURCE_DIR) + "/docs/capture.md");
  ASSERT_TRUE(file) << "docs/capture.md";
  const std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  const auto at = text.find("`format=");
  ASSERT_NE(at, std::string::npos) << "docs/capture.md names no format= option";
  const auto begin = at + 8, end = text.find('`', begin);
  std::set<std::string> listed;
  std::stringstream names(text.substr(begin, end - begin));
  for (std::string one; std::getline(names, one, '|');) listed.insert(one);
  std::set<std::string> table;
  for (const PixelFormat f : pixel_formats()) table.insert(std::string(name(f)));
  EXPECT_EQ(listed, table);
}

// The byte order is V4L2's (v4l2_fourcc: first character in the lowest byte), built here
// by hand so that the test does not share the table's helper.
constexpr std::uint32_t le_bytes(unsigned char a, unsigned char b, unsigned char c, unsigned char d) {
  return std::uint32_t{a} | std::uint32_t{b} << 8 | std::uint32_t{c} << 16 | std::uint32_t{d} << 24;
}

TEST(PixelFormat, FourccTextShowsPrintableBytesAsTheyAre) {
  EXPECT_EQ(fourcc_text(le_bytes('Y', 'U', 'Y', 'V')), "YUYV");
  EXPECT_EQ(fourcc_text(le_bytes('B', 'A', '8', '1')), "BA81");  // a code divcam does not handle
  EXPECT_EQ(fourcc_text(le_bytes('Y', '1', '0', ' ')), "Y10 ");   // the padding space stays
  EXPECT_EQ(fourcc_text(le_bytes('~', '!', '0', 'z')), "~!0z");
  for (const PixelFormat f : pixel_formats()) EXPECT_EQ(fourcc_text(fourcc(f)).size(), 4u) << name(f);
}

TEST(PixelFormat, FourccTextShowsUnprintableBytesAsQuestionMarks) {
  EXPECT_EQ(fourcc_text(0), "????");
  EXPECT_EQ(fourcc_text(le_bytes('M', '\n', 0x1B, 'G')), "M??G");  // no newline or escape into a log
  EXPECT_EQ(fourcc_text(le_bytes(0x7F, 0x80, 0xFF, 'A')), "???A");  // DEL and bytes above ASCII
  EXPECT_EQ(fourcc_text(le_bytes(0x1F, ' ', '~', 0x7F)), "? ~?");    // either side of the range
}

}  // namespace
}  // namespace divcam::image
