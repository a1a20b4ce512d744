// What real photographs have beyond a sharp, evenly lit render: motion blur, uneven
// light, a hand in front of the board, 16-bit samples. Each is measured in the image
// against its own definition: edge profiles against the average along the path, column
// levels against the gain plane, covered pixels against the occlusion flags and the
// apriltag detector, stored values against the bit depth.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "apriltag_probe.hpp"
#include "divcam/core/error.hpp"
#include "divcam/synth/output.hpp"
#include "divcam/synth/sequence.hpp"

namespace divcam::synth {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

Camera camera_of(int width, int height) {
  Camera camera;
  camera.width = width;
  camera.height = height;
  return camera;
}

// Radiance 0.2 before `edge` and 0.8 from it on, along columns (vertical edge) or rows.
cv::Mat step_image(int width, int height, int edge, bool vertical_edge) {
  cv::Mat radiance(height, width, CV_32FC1, cv::Scalar(0.2));
  const cv::Rect bright =
      vertical_edge ? cv::Rect(edge, 0, width - edge, height) : cv::Rect(0, edge, width, height - edge);
  radiance(bright).setTo(0.8);
  return radiance;
}

// The definition of the blur on a step: the average, over the path, of the image
// interpolated linearly between pixel centers, here the step from 0 (pixel edge - 1) to
// 1 (pixel edge), with the path's extent across the edge `extent`.
double blurred_step(double x, int edge, double extent) {
  const int n = 20000;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += std::clamp(x + ((i + 0.5) / n - 0.5) * extent - (edge - 1), 0.0, 1.0);
  return sum / n;
}

// Distance between the profile's 10% and 90% crossings (linear between samples).
double rise_10_90(const std::vector<double>& profile) {
  const double lo = profile.front(), hi = profile.back();
  auto crossing = [&](double share) {
    const double level = lo + share * (hi - lo);
    for (std::size_t i = 1; i < profile.size(); ++i)
      if (profile[i] >= level) return (i - 1) + (level - profile[i - 1]) / (profile[i] - profile[i - 1]);
    return static_cast<double>(profile.size());
  };
  return crossing(0.9) - crossing(0.1);
}

TEST(MotionBlur, StepEdgesSpreadByThePathAlongTheMotionOnly) {
  const int size = 200, edge = 100;
  const double length = 12.0;
  for (const double degrees : {0.0, 30.0, 90.0}) {
    Effects effects;
    effects.motion_blur_length = length;
    effects.motion_blur_angle = degrees * kDegree;
    for (const bool vertical_edge : {true, false}) {
      const cv::Mat image = apply_effects(step_image(size, size, edge, vertical_edge), camera_of(size, size), effects);
      // The path's extent across the edge: its x extent for a vertical edge.
      const double extent = length * std::abs(vertical_edge ? std::cos(effects.motion_blur_angle)
                                                            : std::sin(effects.motion_blur_angle));
      std::vector<double> profile;
      for (int i = edge - 20; i < edge + 20; ++i) {
        const double measured =
            vertical_edge ? image.at<std::uint8_t>(size / 2, i) : image.at<std::uint8_t>(i, size / 2);
        EXPECT_NEAR(measured, 51.0 + 153.0 * blurred_step(i, edge, extent), 0.6)
            << degrees << " degrees, " << (vertical_edge ? "vertical" : "horizontal") << " edge, pixel " << i;
        profile.push_back(measured);
      }
      // Along the motion a ramp of 0.8 L (the path's extent); across it the edge stays sharp.
      const double rise = rise_10_90(profile);
      if (extent > 10.0) {  // clear of the ramp's rounded ends (the interpolation, +-1 px)
        EXPECT_NEAR(rise, 0.8 * extent, 0.3) << degrees << " degrees";
      } else if (extent < 1e-6) {
        EXPECT_LT(rise, 1.0) << degrees << " degrees";
      }
    }
  }
}

TEST(MotionBlur, SmearsABoardAlongTheMotionAndLeavesTheNoiseSharp) {
  SynthSettings s;
  s.camera.width = 480;
  s.camera.height = 320;
  s.camera.lens = DivisionLens{-0.1};
  s.board = board::parse_board_spec("tags:1x2:0.08:0.3");  // cells of 17 px, edges long against the path
  s.render.supersampling = 2;
  auto energy = [](const cv::Mat& m, bool dx) {
    cv::Mat d;
    cv::Sobel(m, d, CV_32F, dx ? 1 : 0, dx ? 0 : 1);
    return cv::norm(d);
  };
  const cv::Mat sharp = render_frame(s).image;
  for (const double degrees : {0.0, 90.0}) {
    s.effects.motion_blur_length = 10.0;
    s.effects.motion_blur_angle = degrees * kDegree;
    const cv::Mat blurred = render_frame(s).image;
    const bool along_x = degrees == 0.0;
    // Gradient energy (L2) along the motion about halves; across it, most stays.
    EXPECT_LT(energy(blurred, along_x), 0.6 * energy(sharp, along_x)) << degrees;
    EXPECT_GT(energy(blurred, !along_x), 0.8 * energy(sharp, !along_x)) << degrees;
  }
  // Noise comes after the blur: its sigma is what was asked for.
  Effects effects;
  effects.motion_blur_length = 15.0;
  effects.noise_sigma = 5.0;
  cv::Scalar mean, sd;
  cv::meanStdDev(apply_effects(cv::Mat(200, 300, CV_32FC1, cv::Scalar(0.4)), camera_of(300, 200), effects), mean, sd);
  EXPECT_NEAR(sd[0], 5.0, 0.2);
}

TEST(LightRamp, FlatWhiteFollowsTheGainPlane) {
  const int width = 400, height = 300;
  const cv::Mat flat(height, width, CV_32FC1, cv::Scalar(0.8));  // 204 grey levels
  for (const double degrees : {0.0, 90.0, 225.0}) {
    Effects effects;
    effects.light_ramp = 2.0;
    effects.light_ramp_angle = degrees * kDegree;
    const cv::Mat image = apply_effects(flat, camera_of(width, height), effects);
    const cv::Vec3d plane = light_gain_plane(effects, width, height);
    for (int v = 0; v < height; v += 7)
      for (int u = 0; u < width; u += 7)
        ASSERT_NEAR(image.at<std::uint8_t>(v, u), 204.0 * (plane[0] + plane[1] * u + plane[2] * v), 0.51)
            << degrees << " degrees at " << u << ", " << v;
    // The brightest and darkest image corners (the ramp's extremes) 2:1, measured.
    const double du = std::cos(effects.light_ramp_angle), dv = std::sin(effects.light_ramp_angle);
    const cv::Point bright(du > 0.5 ? width - 1 : 0, dv > 0.5 ? height - 1 : 0);
    const cv::Point dark(du < -0.5 ? width - 1 : 0, dv < -0.5 ? height - 1 : 0);
    auto level = [&](cv::Point p) {  // mean of the 5 x 5 pixels at that corner
      const cv::Rect box(std::clamp(p.x - 2, 0, width - 5), std::clamp(p.y - 2, 0, height - 5), 5, 5);
      return cv::mean(image(box))[0];
    };
    EXPECT_NEAR(level(bright) / level(dark), 2.0, 0.06) << degrees;
    EXPECT_NEAR(level(bright), 204.0, 2.0) << degrees << ": the ramp only darkens";
  }
  // Noise comes after the ramp: as strong on the dark side as on the bright one.
  Effects effects;
  effects.light_ramp = 3.0;
  effects.noise_sigma = 4.0;
  const cv::Vec3d plane = light_gain_plane(effects, width, height);
  cv::Mat residual;
  apply_effects(flat, camera_of(width, height), effects).convertTo(residual, CV_32F);
  for (int u = 0; u < width; ++u) residual.col(u) -= 204.0 * (plane[0] + plane[1] * u);
  cv::Scalar mean, dark_sd, bright_sd;
  cv::meanStdDev(residual(cv::Rect(0, 0, 40, height)), mean, dark_sd);
  cv::meanStdDev(residual(cv::Rect(width - 40, 0, 40, height)), mean, bright_sd);
  EXPECT_NEAR(dark_sd[0], 4.0, 0.2);
  EXPECT_NEAR(bright_sd[0], 4.0, 0.2);
}

SynthSettings occlusion_scene(double fraction, Side side) {
  SynthSettings s;
  s.camera.width = 640;
  s.camera.height = 400;
  s.camera.lens = DivisionLens{-0.2};
  s.render.supersampling = 2;
  s.occlusion = {fraction, side};
  return s;
}

BoardTruth truth_of(const SynthSettings& s) {
  const board::Board board(s.board);
  return board_truth(s.camera, board,
                     frame_board(s.camera, board, s.coverage, s.board_yaw, s.board_pitch, s.board_roll), s.effects,
                     {}, s.occlusion);
}

TEST(Occlusion, FlagsAndSharesAgreeWithThePixelsCovered) {
  SynthSettings s = occlusion_scene(0.3, Side::right);
  const BoardTruth truth = truth_of(s);
  const cv::Mat covered = render_frame(s).image;
  s.occlusion = {};
  const cv::Mat clear = render_frame(s).image;
  ASSERT_TRUE(truth.occluder);
  cv::Mat changed = covered != clear;
  // Only pixels inside the outline are touched.
  for (int v = 0; v < changed.rows; ++v)
    for (int u = 0; u < changed.cols; ++u)
      if (changed.at<std::uint8_t>(v, u)) {
        ASSERT_TRUE(truth.occluder->covers(Vec2(u, v))) << u << ", " << v;
      }
  int in_image = 0, occluded = 0;
  for (const TagTruth& tag : truth.tags) {
    if (!tag.in_image) continue;
    ++in_image;
    occluded += tag.occluded;
    std::vector<cv::Point> corners;
    for (const auto& c : tag.corners_px) corners.emplace_back(cvRound(c->x()), cvRound(c->y()));
    cv::Mat region = cv::Mat::zeros(changed.size(), CV_8UC1);
    cv::fillConvexPoly(region, corners, 255);
    const double changed_share = static_cast<double>(cv::countNonZero(region & changed)) / cv::countNonZero(region);
    EXPECT_NEAR(changed_share, tag.occluded_share, 0.05) << "tag " << tag.id;
    if (tag.occluded_share > 0.02) {
      EXPECT_TRUE(tag.occluded) << "tag " << tag.id;
    }
    if (!tag.occluded) {
      cv::erode(region, region, cv::Mat(), cv::Point(-1, -1), 2);  // clear of the rasterised outline
      EXPECT_EQ(cv::countNonZero(region & changed), 0) << "tag " << tag.id;
    }
  }
  EXPECT_GE(occluded, static_cast<int>(std::lround(0.3 * in_image)));
  EXPECT_LT(occluded, in_image);
  // Lines: sampled along their edge segments, through the camera. An edge pixel is a mix
  // of black and white, as grey as the occluder can be, so a sample counts as covered
  // when a pixel next to it changed.
  const board::Board board(s.board);
  cv::Mat near_changed;
  cv::dilate(changed, near_changed, cv::Mat());
  int occluded_lines = 0;
  for (std::size_t i = 0; i < board.lines().size(); ++i) {
    const board::BoardLine& line = board.lines()[i];
    int hit = 0, samples = 0;
    for (const board::EdgeSegment& segment : line.segments)
      for (double t = segment.from; t <= segment.to; t += 0.002) {
        const board::Vec2 p = line.point + t * line.direction;
        const auto px = truth.camera.project(truth.board_pose.apply(Vec3(p.x(), p.y(), 0)));
        if (!px || px->x() < 0 || px->y() < 0 || px->x() > changed.cols - 1 || px->y() > changed.rows - 1) continue;
        ++samples;
        hit += near_changed.at<std::uint8_t>(cvRound(px->y()), cvRound(px->x())) != 0;
      }
    const LineTruth& t = truth.lines[i];
    occluded_lines += t.occluded;
    if (!t.occluded) {
      EXPECT_EQ(hit, 0) << "line " << i;
    }
    if (samples > 0) {
      EXPECT_NEAR(static_cast<double>(hit) / samples, t.occluded_share, 0.05) << "line " << i;
    }
  }
  EXPECT_GT(occluded_lines, 0);
  EXPECT_LT(occluded_lines, static_cast<int>(board.lines().size()));
}

TEST(Occlusion, TheDetectorLosesTheCoveredTagsAndFindsTheRest) {
  SynthSettings s = occlusion_scene(0.4, Side::left);
  s.effects.noise_sigma = 1.5;
  const board::Board board(s.board);
  const SynthFrame frame = render_frame(s);
  std::set<int> found;
  for (const testing::FoundTag& tag : testing::apriltag_tags(frame.image, board.spec())) found.insert(tag.id);
  int hidden = 0;
  for (const auto& tag : frame.truth["tags"]) {
    if (!tag["in_image"].get<bool>()) continue;
    const int id = tag["id"].get<int>();
    if (!tag["occluded"].get<bool>()) {
      EXPECT_TRUE(found.count(id)) << "unoccluded tag " << id << " not found";
    }
    if (tag["occluded_share"].get<double>() > 0.4) {
      EXPECT_FALSE(found.count(id)) << "tag " << id << " found under the occluder";
      ++hidden;
    }
  }
  EXPECT_GT(hidden, 0);
}

TEST(Occlusion, ReachesInFromItsSideOverTheAskedShare) {
  for (const Side side : {Side::left, Side::right, Side::top, Side::bottom})
    for (const double fraction : {0.1, 0.5, 1.0}) {
      const BoardTruth truth = truth_of(occlusion_scene(fraction, side));
      int in_image = 0, occluded = 0;
      double near_side = 0.0, far_side = 0.0;  // mean depth from the side of occluded / other tags
      for (const TagTruth& tag : truth.tags) {
        if (!tag.in_image) continue;
        ++in_image;
        const Vec2 center = 0.25 * (*tag.corners_px[0] + *tag.corners_px[1] + *tag.corners_px[2] + *tag.corners_px[3]);
        const double depth = (center - truth.occluder->center).dot(truth.occluder->axis);
        (tag.occluded ? near_side : far_side) += depth;
        occluded += tag.occluded;
      }
      ASSERT_GT(in_image, 0);
      const int wanted = std::max(1, static_cast<int>(std::lround(fraction * in_image)));
      EXPECT_GE(occluded, wanted) << name(side) << " " << fraction;
      // Tags at one depth from the side are reached together: at most a row or column more.
      EXPECT_LE(occluded, std::min(in_image, wanted + 6)) << name(side) << " " << fraction;
      if (occluded < in_image) {
        EXPECT_LT(near_side / occluded, far_side / (in_image - occluded)) << name(side) << " " << fraction;
      }
    }
}

TEST(Occlusion, RefusesWhatItCannotDo) {
  EXPECT_THROW(truth_of(occlusion_scene(1.5, Side::left)), Error);
  SynthSettings rails = occlusion_scene(0.3, Side::left);
  rails.scene = SceneKind::rails;
  EXPECT_THROW(rails.validate(), Error);
  SynthSettings away = occlusion_scene(0.3, Side::left);
  away.coverage = 8.0;  // every tag larger than the image
  EXPECT_THROW(truth_of(away), Error);
  EXPECT_EQ(parse_side("bottom"), Side::bottom);
  EXPECT_FALSE(parse_side("up"));
}

TEST(BitDepth, StoredValuesFollowTheDepth) {
  const Camera camera = camera_of(300, 40);
  const cv::Mat flat(40, 300, CV_32FC1, cv::Scalar(0.31));  // 79.05 grey levels
  // A ramp from black past white, to see clipping at the top.
  cv::Mat ramp(40, 300, CV_32FC1);
  for (int u = 0; u < 300; ++u) ramp.col(u).setTo(1.2 * u / 299.0);
  for (const int bits : {8, 12, 16}) {
    Effects effects;
    effects.bit_depth = bits;
    const cv::Mat image = apply_effects(flat, camera, effects);
    ASSERT_EQ(image.depth(), bits == 8 ? CV_8U : CV_16U);
    const double levels = (1 << bits) - 1;
    EXPECT_EQ(cv::norm(image, cv::NORM_INF), (bits == 12 ? 16 : 1) * std::round(79.05 * levels / 255.0)) << bits;
    EXPECT_EQ(effects.full_scale(), bits == 8 ? 255 : bits == 12 ? 65520 : 65535);
    double lo = 0.0, hi = 0.0;
    cv::Mat clipped;
    apply_effects(ramp, camera, effects).convertTo(clipped, CV_32S);
    cv::minMaxLoc(clipped, &lo, &hi);
    EXPECT_EQ(lo, 0.0) << bits;
    EXPECT_EQ(hi, effects.full_scale()) << bits << ": clipped at full scale, not wrapped";
    // Noise and quantisation at the depth: sigma in 8-bit grey levels, every stored value
    // a multiple of the sample step, far more distinct values than 8 bits have.
    effects.noise_sigma = 2.0;
    cv::Mat noisy;
    apply_effects(cv::Mat(200, 300, CV_32FC1, cv::Scalar(0.31)), camera_of(300, 200), effects).convertTo(noisy, CV_32S);
    cv::Scalar mean, sd;
    cv::meanStdDev(noisy, mean, sd);
    EXPECT_NEAR(sd[0] / (effects.full_scale() / 255.0), 2.0, 0.1) << bits;
    std::set<int> values(noisy.begin<int>(), noisy.end<int>());
    for (const int value : values) ASSERT_EQ(value % effects.sample_step(), 0) << bits;
    if (bits > 8) {
      EXPECT_GT(values.size(), 100u) << bits;
    }
  }
  Effects bad;
  bad.bit_depth = 10;
  EXPECT_THROW(bad.validate(), Error);
  bad.bit_depth = 16;
  bad.jpeg_quality = 90;
  EXPECT_THROW(bad.validate(), Error);
}

TEST(BitDepth, SixteenBitFramesGoToPngAndTiffOnly) {
  const std::filesystem::path dir = std::filesystem::path(DIVCAM_BINARY_DIR) / "test-scratch" / "synth";
  std::filesystem::create_directories(dir);
  SynthSettings s;
  s.camera.width = 320;
  s.camera.height = 240;
  s.render.supersampling = 1;
  s.effects.bit_depth = 12;
  const SynthFrame frame = render_frame(s);
  for (const char* name : {"deep.png", "deep.tiff"}) {
    FrameWriter writer((dir / name).string(), 1, 320, 240, false, 30);
    writer.write(frame);
    const cv::Mat back = cv::imread((dir / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(back.type(), CV_16UC1) << name;
    EXPECT_EQ(cv::norm(back, frame.image, cv::NORM_INF), 0.0) << name;
  }
  EXPECT_EQ(frame.truth["effects"]["bit_depth"], 12);
  EXPECT_EQ(frame.truth["effects"]["full_scale"], 65520);
  EXPECT_THROW(FrameWriter((dir / "deep.jpg").string(), 1, 320, 240, false, 30).write(frame), Error);
  EXPECT_THROW(FrameWriter((dir / "deep.avi").string(), 1, 320, 240, false, 30).write(frame), Error);
  EXPECT_THROW(FrameWriter((dir / "deep2.png").string(), 1, 320, 240, false, 30, image::PixelFormat::GREY).write(frame),
               Error);
}

TEST(Settings, MotionBlurAndLightRampTakeAnOptionalAngle) {
  SynthSettings s;
  apply_setting(s, "motion_blur", "10,90");
  EXPECT_DOUBLE_EQ(s.effects.motion_blur_length, 10.0);
  EXPECT_NEAR(s.effects.motion_blur_angle, std::numbers::pi / 2, 1e-15);
  apply_setting(s, "light_ramp", "2.5");
  EXPECT_DOUBLE_EQ(s.effects.light_ramp, 2.5);
  EXPECT_DOUBLE_EQ(s.effects.light_ramp_angle, 0.0);
  EXPECT_THROW(apply_setting(s, "motion_blur", "10,x"), Error);
  s.effects.light_ramp = 0.5;
  EXPECT_THROW(s.validate(), Error);
}

}  // namespace
}  // namespace divcam::synth
