// Live-source URIs: `v4l2:` and `libcamera:` with their options, and errors that name
// the URI and the bad part.
#include <gtest/gtest.h>

#include "divcam/capture/libcamera_source.hpp"
#include "divcam/capture/v4l2_options.hpp"
#include "divcam/core/error.hpp"

namespace divcam::capture {
namespace {

TEST(LiveUri, V4l2PathsStableIdsAndOptions) {
  EXPECT_EQ(parse_v4l2_uri("v4l2:/dev/video0").path, "/dev/video0");
  EXPECT_EQ(parse_v4l2_uri("v4l2:by-id:usb-046d_C920-video-index0").path,
            "/dev/v4l/by-id/usb-046d_C920-video-index0");
  const auto o = parse_v4l2_uri("v4l2:/dev/video2?format=mjpeg&size=1280x720&fps=30&buffers=6&raw=1&ctrl.gain=12&"
                                "ctrl.exposure_time_absolute=250");
  EXPECT_EQ(o.format, image::PixelFormat::MJPEG);
  EXPECT_EQ(o.width, 1280);
  EXPECT_EQ(o.height, 720);
  EXPECT_DOUBLE_EQ(o.fps, 30.0);
  EXPECT_EQ(o.buffer_count, 6u);
  EXPECT_FALSE(o.decode_mjpeg);
  EXPECT_EQ(o.controls.at("gain"), 12);
  EXPECT_EQ(o.controls.at("exposure_time_absolute"), 250);
}

TEST(LiveUri, LibcameraIndexIdAndOptions) {
  EXPECT_EQ(parse_libcamera_uri("libcamera:0").camera, "0");
  EXPECT_EQ(parse_libcamera_uri("libcamera:/base/soc/i2c0mux/i2c@1/imx219@10").camera,
            "/base/soc/i2c0mux/i2c@1/imx219@10");
  const auto o = parse_libcamera_uri("libcamera:1?format=NV12&size=640x480&fps=15&ctrl.AnalogueGain=2.5");
  EXPECT_EQ(o.format, image::PixelFormat::NV12);
  EXPECT_EQ(o.width, 640);
  EXPECT_DOUBLE_EQ(o.fps, 15.0);
  EXPECT_DOUBLE_EQ(o.controls.at("AnalogueGain"), 2.5);
}

TEST(LiveUri, ErrorsNameTheProblem) {
  const auto message = [](auto parse, const std::string& uri) {
    try {
      parse(uri);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const auto v4l2 = [](const std::string& uri) { return parse_v4l2_uri(uri); };
  const auto lc = [](const std::string& uri) { return parse_libcamera_uri(uri); };
  EXPECT_NE(message(v4l2, "v4l2:").find("names no device"), std::string::npos);
  EXPECT_NE(message(v4l2, "v4l2:by-id:").find("names no device"), std::string::npos);
  EXPECT_NE(message(v4l2, "v4l2:/dev/video0?format=RGB565").find("unknown format 'RGB565'"), std::string::npos);
  EXPECT_NE(message(v4l2, "v4l2:/dev/video0?size=640").find("size must be WxH"), std::string::npos);
  EXPECT_NE(message(v4l2, "v4l2:/dev/video0?size=0x480").find("size must be WxH"), std::string::npos);
  EXPECT_NE(message(v4l2, "v4l2:/dev/video0?fps=-1").find("fps must be positive"), std::string::npos);
  EXPECT_NE(message(v4l2, "v4l2:/dev/video0?buffers=0").find("buffers must be a whole number from 1 to 32"),
            std::string::npos);
  EXPECT_NE(message(v4l2, "v4l2:/dev/video0?ctrl.gain=1.5").find("integers"), std::string::npos);
  EXPECT_NE(message(v4l2, "v4l2:/dev/video0?ctrl.gain=1e73").find("ctrl.gain is out of range"), std::string::npos);
  EXPECT_NE(message(v4l2, "v4l2:/dev/video0?gain=1").find("unknown option 'gain'"), std::string::npos);
  EXPECT_NE(message(v4l2, "v4l2:/dev/video0?fps").find("options are key=value"), std::string::npos);
  EXPECT_NE(message(lc, "libcamera:0?fps=abc").find("fps must be a number"), std::string::npos);
}

// Both backends take the shared keys through one parser: the same query gives the same
// options and the same errors (after the URI each message starts with).
TEST(LiveUri, BothBackendsParseTheSharedKeysAlike) {
  const std::string query = "?format=YUYV&size=800x600&fps=25&buffers=3&raw=1&ctrl.Brightness=7";
  const auto v = parse_v4l2_uri("v4l2:/dev/video1" + query);
  const auto l = parse_libcamera_uri("libcamera:0" + query);
  EXPECT_EQ(v.format, l.format);
  EXPECT_EQ(v.width, l.width);
  EXPECT_EQ(v.height, l.height);
  EXPECT_DOUBLE_EQ(v.fps, l.fps);
  EXPECT_EQ(v.buffer_count, l.buffer_count);
  EXPECT_EQ(v.decode_mjpeg, l.decode_mjpeg);
  EXPECT_DOUBLE_EQ(static_cast<double>(v.controls.at("Brightness")), l.controls.at("Brightness"));
  // Defaults when a key is absent.
  const auto plain = parse_libcamera_uri("libcamera:0?raw=0");
  EXPECT_EQ(plain.buffer_count, LibcameraOptions{}.buffer_count);
  EXPECT_TRUE(plain.decode_mjpeg);
  EXPECT_FALSE(plain.format.has_value());

  const auto error_after_uri = [](auto parse, const std::string& uri) {
    try {
      parse(uri);
    } catch (const Error& e) {
      const std::string message = e.what();
      const std::string prefix = "'" + uri + "': ";
      return message.starts_with(prefix) ? message.substr(prefix.size()) : "unexpected: " + message;
    }
    return std::string("no error");
  };
  for (const std::string bad : {"?buffers=33", "?size=640x", "?fps=0", "?format=RGB565", "?exposure=1", "?ctrl.x=y",
                                "?raw=yes", "?=1"}) {
    SCOPED_TRACE(bad);
    const std::string v4l2 = error_after_uri([](const std::string& u) { return parse_v4l2_uri(u); }, "v4l2:/dev/video0" + bad);
    EXPECT_EQ(v4l2, error_after_uri([](const std::string& u) { return parse_libcamera_uri(u); }, "libcamera:0" + bad));
    EXPECT_NE(v4l2, "no error");
    EXPECT_EQ(v4l2.find("unexpected"), std::string::npos) << v4l2;
  }
}

}  // namespace
}  // namespace divcam::capture
