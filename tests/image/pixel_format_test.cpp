// The pixel format table: every format's name and V4L2 code map back to it, and the lists
// that help texts and errors show hold every format once.
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace divcam::image
