// The pixel format table: every format's name and V4L2 code map back to it, and the lists
// that help texts and errors show hold every format once.
#include <gtest/gtest.h>

#include <cstdint>
#include <set>
#include <string>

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
