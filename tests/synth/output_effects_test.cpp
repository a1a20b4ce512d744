// Outputs (images, videos, raw frames in the pixel formats, truth JSON beside them), image
// effects against their definitions, and the settings parser's errors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "divcam/core/error.hpp"
#include "divcam/image/convert.hpp"
#include "divcam/synth/output.hpp"
#include "divcam/synth/sequence.hpp"

namespace divcam::synth {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(DIVCAM_BINARY_DIR) / "test-scratch" / "synth";
  fs::create_directories(dir);
  return dir / name;
}

SynthSettings small_board(bool colour) {
  SynthSettings s;
  s.camera.width = 320;
  s.camera.height = 240;
  s.camera.lens = DivisionLens{-0.2};
  s.render.supersampling = 2;
  s.render.colour = colour;
  return s;
}

nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

TEST(PixelFormats, RoundTripThroughFromMat) {
  const cv::Mat bgr = render_frame(small_board(true)).image;
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::norm(through_format(bgr, image::PixelFormat::BGR24), bgr, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(through_format(grey, image::PixelFormat::GREY), grey, cv::NORM_INF), 0.0);
  // YUYV and NV12 keep the image's structure (their exact luma levels depend on
  // image::from_mat's and to_bgr's YUV ranges, which are the image subsystem's).
  for (auto format : {image::PixelFormat::YUYV, image::PixelFormat::NV12}) {
    const cv::Mat back = through_format(grey, format);
    ASSERT_EQ(back.size(), grey.size());
    cv::Mat a, b;
    grey.convertTo(a, CV_32F);
    back.convertTo(b, CV_32F);
    cv::Scalar ma, sa, mb, sb;
    cv::meanStdDev(a, ma, sa);
    cv::meanStdDev(b, mb, sb);
    const double correlation = cv::mean((a - ma[0]).mul(b - mb[0]))[0] / (sa[0] * sb[0]);
    EXPECT_GT(correlation, 0.999) << image::name(format);
  }
  EXPECT_GT(cv::PSNR(through_format(bgr, image::PixelFormat::MJPEG, 95), bgr), 35.0);
}

TEST(FrameWriter, ImageGetsItsTruthBeside) {
  const fs::path png = scratch("board.png");
  const SynthFrame frame = render_frame(small_board(false));
  {
    FrameWriter writer(png.string(), 1, 320, 240, false, 30);
    writer.write(frame);
  }
  const cv::Mat back = cv::imread(png.string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(cv::norm(back, frame.image, cv::NORM_INF), 0.0);
  const auto truth = read_json(scratch("board.json"));
  EXPECT_EQ(truth["scene"], "board");
  EXPECT_DOUBLE_EQ(truth["camera"]["lens"]["alpha"].get<double>(), -0.2);
  EXPECT_EQ(truth["tags"].size(), 24u);
  EXPECT_EQ(truth["tags"][5]["corners_px"], frame.truth["tags"][5]["corners_px"]);
}

TEST(FrameWriter, RawFramesHoldThePixelFormatBytes) {
  const fs::path raw = scratch("rails.raw");
  SynthSettings s = small_board(false);
  s.scene = SceneKind::rails;
  s.motion = true;
  std::vector<SynthFrame> frames;
  {
    FrameWriter writer(raw.string(), 3, 320, 240, false, 30, image::PixelFormat::YUYV);
    for (int i = 0; i < 3; ++i) {
      frames.push_back(render_frame(s, i));
      writer.write(frames.back());
    }
    writer.close();
  }
  const std::size_t bytes = image::frame_bytes(image::PixelFormat::YUYV, 320, 240, 640);
  ASSERT_EQ(fs::file_size(raw), 3 * bytes);
  std::ifstream in(raw, std::ios::binary);
  std::vector<std::uint8_t> data(3 * bytes);
  in.read(reinterpret_cast<char*>(data.data()), static_cast<std::streamsize>(data.size()));
  for (int i = 0; i < 3; ++i) {
    const image::FrameView view{image::PixelFormat::YUYV, 320, 240, 640, {data.data() + i * bytes, bytes}};
    cv::Mat luma, expected;
    image::to_grey(view, luma);
    // YUYV carries BT.601 limited-range luma: Y = 16 + 219 g / 255.
    frames[i].image.convertTo(expected, CV_8U, 219.0 / 255.0, 16.0);
    EXPECT_LE(cv::norm(luma, expected, cv::NORM_INF), 1.0) << "frame " << i;
  }
  const auto truth = read_json(scratch("rails.json"));
  ASSERT_EQ(truth["frames"].size(), 3u);
  EXPECT_EQ(truth["frames"][2]["raw_offset"].get<std::size_t>(), 2 * bytes);
  EXPECT_EQ(truth["frames"][1]["pixel_format"], "YUYV");
  EXPECT_DOUBLE_EQ(truth["frames"][0]["track_distance"].get<double>(), 4.5);
  // Driving along: the camera moved between frames.
  EXPECT_GT(truth["frames"][2]["view"]["along"].get<double>(), truth["frames"][0]["view"]["along"].get<double>());
}

TEST(FrameWriter, VideoHoldsEveryFrame) {
  const fs::path avi = scratch("board.avi");
  SynthSettings s = small_board(true);
  s.motion = true;
  {
    FrameWriter writer(avi.string(), 4, 320, 240, true, 10);
    for (int i = 0; i < 4; ++i) writer.write(render_frame(s, i));
  }
  cv::VideoCapture capture(avi.string());
  ASSERT_TRUE(capture.isOpened());
  int count = 0;
  for (cv::Mat frame; capture.read(frame);) ++count;
  EXPECT_EQ(count, 4);
  EXPECT_EQ(read_json(scratch("board.json"))["frames"].size(), 4u);
}

TEST(FrameWriter, RefusesWhatItCannotWrite) {
  EXPECT_THROW(FrameWriter(scratch("x.unknownext").string(), 1, 64, 64, false, 30), Error);
  EXPECT_THROW(FrameWriter(scratch("x.png").string(), 2, 64, 64, false, 30), Error);  // needs %04d
  EXPECT_THROW(FrameWriter(scratch("x.raw").string(), 1, 64, 64, false, 30), Error);  // needs a format
  EXPECT_EQ(truth_path("out/b_%04d.png", 7), "out/b_0007.json");
}

TEST(Effects, NoiseExposureAndVignettingFollowTheirDefinitions) {
  Camera camera;
  camera.width = 400;
  camera.height = 300;
  const cv::Mat flat(300, 400, CV_32FC1, cv::Scalar(0.4));
  Effects noisy;
  noisy.noise_sigma = 6.0;
  cv::Scalar mean, sd;
  cv::meanStdDev(apply_effects(flat, camera, noisy), mean, sd);
  EXPECT_NEAR(mean[0], 102.0, 0.2);
  EXPECT_NEAR(sd[0], 6.0, 0.2);  // plus 8-bit rounding (1/12 variance)
  Effects bright;
  bright.exposure = 1.5;
  EXPECT_EQ(apply_effects(flat, camera, bright).at<std::uint8_t>(10, 10), 153);
  Effects vignette;
  vignette.vignetting = 0.4;
  const cv::Mat v = apply_effects(flat, camera, vignette);
  // Gain 1 - v |x|^2 (Eq. 1's x): |x| ~ 1 at the corner pixel, 0 at the center.
  const double corner_x2 = camera.normalization().to_normalized(Vec2(0, 0)).squaredNorm();
  EXPECT_NEAR(v.at<std::uint8_t>(0, 0), 102.0 * (1 - 0.4 * corner_x2), 0.6);
  EXPECT_NEAR(v.at<std::uint8_t>(150, 200), 102.0, 0.6);
  Effects bad;
  bad.noise_sigma = -1;
  EXPECT_THROW(apply_effects(flat, camera, bad), Error);
  bad = Effects{};
  bad.jpeg_quality = 101;
  EXPECT_THROW(bad.validate(), Error);
}

TEST(Effects, BlurAndJpegSoftenEdges) {
  SynthSettings s = small_board(false);
  const cv::Mat sharp = render_frame(s).image;
  s.effects.blur_sigma = 1.5;
  const cv::Mat blurred = render_frame(s).image;
  s.effects = Effects{};
  s.effects.jpeg_quality = 20;
  const cv::Mat jpeg = render_frame(s).image;
  auto gradient_energy = [](const cv::Mat& m) {
    cv::Mat dx;
    cv::Sobel(m, dx, CV_32F, 1, 0);
    return cv::norm(dx);
  };
  EXPECT_LT(gradient_energy(blurred), 0.7 * gradient_energy(sharp));
  EXPECT_GT(cv::norm(jpeg, sharp, cv::NORM_L1), 0.0);
  EXPECT_GT(cv::PSNR(jpeg, sharp), 25.0);
}

TEST(Settings, ApplySettingParsesAndNamesErrors) {
  SynthSettings s;
  apply_setting(s, "alpha", "-0.3");
  EXPECT_DOUBLE_EQ(std::get<DivisionLens>(s.camera.lens).alpha, -0.3);
  apply_setting(s, "iterated", "-0.1,0.02");
  EXPECT_DOUBLE_EQ(std::get<IteratedLens>(s.camera.lens).alpha2, 0.02);
  apply_setting(s, "size", "640x480");
  EXPECT_EQ(s.camera.height, 480);
  apply_setting(s, "board", "kalibr:5x5:0.05:0.3");
  EXPECT_EQ(s.board.style, board::BoardStyle::kalibr);
  apply_setting(s, "yaw", "90");
  EXPECT_NEAR(s.board_yaw, 1.5707963267948966, 1e-15);
  apply_setting(s, "shutter", "0.02");
  EXPECT_DOUBLE_EQ(s.shutter, 0.02);
  auto message = [&](const char* key, const char* value) {
    try {
      apply_setting(s, key, value);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(message("alpha", "x").find("alpha='x': expected a number"), std::string::npos);
  EXPECT_NE(message("brown", "0.1").find("two numbers"), std::string::npos);
  EXPECT_NE(message("view", "sky").find("cab or pole"), std::string::npos);
  EXPECT_NE(message("colour", "maybe").find("0 or 1"), std::string::npos);
  EXPECT_NE(message("zoom", "2").find("unknown synth setting 'zoom'"), std::string::npos);
  s = SynthSettings{};
  s.scene = SceneKind::rails;
  s.rails.track_distance = 1.0;
  EXPECT_THROW(render_frame(s), Error);
  s = SynthSettings{};
  s.scene = SceneKind::rails;
  s.shutter = -0.01;
  EXPECT_THROW(render_frame(s), Error);
}

}  // namespace
}  // namespace divcam::synth
