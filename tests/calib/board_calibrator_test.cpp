// End-to-end calibration on boards rendered by the synthetic camera (synth) with known
// lenses: the estimate against the camera's true parameters, the sampled edge points
// against the true arcs (Sec. 4.2), and the refusals.
#include "divcam/calib/board_calibrator.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <random>
#include <tuple>

#include "divcam/board/board.hpp"
#include "divcam/core/error.hpp"
#include "divcam/model/circle.hpp"
#include "divcam/synth/board_scene.hpp"

namespace divcam::calib {
namespace {

struct Shot {
  board::BoardSpec spec = board::parse_board_spec("kalibr:6x6:0.088:0.3");
  synth::Camera camera;
  double coverage = 0.8;  // of the image height
  double yaw = 0.3, pitch = 0.2, roll = 0.1;
  double noise = 2.0;
  std::uint64_t seed = 1;
  synth::Effects effects{};      // what a real camera adds, besides the noise above
  synth::Occlusion occlusion{};  // a hand over part of the board
};

synth::BoardRendering render(const Shot& s) {
  const board::Board board(s.spec);
  const synth::Pose pose = synth::frame_board(s.camera, board, s.coverage, s.yaw, s.pitch, s.roll);
  synth::Effects effects = s.effects;
  effects.noise_sigma = s.noise;
  effects.seed = s.seed;
  return synth::render_board(s.camera, board, pose, effects, {}, {}, s.occlusion);
}

BoardCalibration calibrate(const Shot& s, const CalibratorOptions& options = {}) {
  BoardCalibrator calibrator(s.spec, options);
  calibrator.add_frame(render(s).image);
  return calibrator.solve();
}

void expect_error(const std::function<void()>& run, const std::string& fragment) {
  try {
    run();
    ADD_FAILURE() << "no error; expected one containing: " << fragment;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

// The target: one 1280x720 frame, noise sigma 2, |alpha error| <= 0.002 over
// [-0.4, 0.2] for both styles, straightness RMS after <= 0.1 px; c from the tilted
// board (Eq. 2) and alpha_hat = alpha c^2 (Eq. 5).
TEST(BoardCalibrator, RecoversAlphaAndFocalLengthOnBothStyles) {
  std::mt19937 rng(2026);
  std::uniform_real_distribution<double> alpha_range(-0.4, 0.2);
  std::uniform_real_distribution<double> turn(-0.35, 0.35);
  for (const char* board : {"kalibr:6x6:0.088:0.3", "tags:5x7:0.08:0.3"}) {
    for (int trial = 0; trial < 2; ++trial) {
      Shot s;
      s.spec = board::parse_board_spec(board);
      const double alpha = alpha_range(rng);
      s.camera.lens = synth::DivisionLens{alpha};
      s.camera.c = 1.0 + 0.4 * trial;
      s.yaw = turn(rng);
      s.pitch = turn(rng);
      s.roll = turn(rng);
      s.seed = rng();
      const BoardCalibration r = calibrate(s);
      const Calibration& c = r.calibration;
      SCOPED_TRACE(std::string(board) + " alpha " + std::to_string(alpha));
      EXPECT_NEAR(c.alpha, alpha, 0.002);
      EXPECT_NEAR(c.alpha, alpha, 6.0 * c.alpha_sigma + 2e-4);  // sigma is honest
      EXPECT_LE(c.rms_px, 0.1);
      EXPECT_GT(r.before.rms_px, c.rms_px);
      EXPECT_EQ(c.lines, 2 * (s.spec.rows + s.spec.cols));  // every board line sampled
      EXPECT_NEAR(c.c, s.camera.c, 0.01 * s.camera.c);
      EXPECT_NEAR(c.alpha_hat, c.alpha * c.c * c.c, 1e-12);
      EXPECT_EQ(c.frames, 1);
      EXPECT_EQ(c.board, board::format_board_spec(s.spec));
    }
  }
}

// A Kalibr board photographed as ordinary cameras do (752x480, blur 0.8 px, noise 3,
// turned 15 and 10 degrees) gives its 24 lines and alpha within 0.002; so does 1280x720
// at a blur of 1.2 px.
TEST(BoardCalibrator, BlurredBoardsGiveEveryLine) {
  for (const auto& [width, height, blur] : {std::tuple{752, 480, 0.8}, std::tuple{1280, 720, 1.2}}) {
    Shot s;
    s.camera.width = width;
    s.camera.height = height;
    s.camera.lens = synth::DivisionLens{-0.3};
    s.coverage = 0.7;
    s.yaw = 15.0 * std::numbers::pi / 180.0;
    s.pitch = 10.0 * std::numbers::pi / 180.0;
    s.roll = 0.0;
    s.noise = 3.0;
    s.effects.blur_sigma = blur;
    const BoardCalibration r = calibrate(s);
    SCOPED_TRACE(testing::Message() << width << "x" << height << " blur " << blur);
    EXPECT_EQ(r.calibration.lines, 24);
    EXPECT_NEAR(r.calibration.alpha, -0.3, 0.002);
  }
}

// What real photographs add, one at a time, on both styles with cells of 3.5 px or more
// and the board a third or more of the frame height: |alpha error| <= 0.002, and never
// beyond 3 sigma.
TEST(BoardCalibrator, HoldsUnderWhatRealCamerasAdd) {
  struct Case {
    const char* name;
    double blur = 0.0;
    int jpeg = 0;
    double ramp = 1.0;
    double motion = 0.0;
    double occluded = 0.0;
  };
  const Case cases[] = {{"blur 1.5", 1.5}, {"jpeg 60", 0.5, 60}, {"light ramp 2:1", 0.5, 0, 2.0},
                        {"motion 2 px", 0.5, 0, 1.0, 2.0}, {"hand over a quarter", 0.5, 0, 1.0, 0.0, 0.25}};
  for (const char* board : {"kalibr:6x6:0.088:0.3", "tags:5x7:0.08:0.3"})
    for (const Case& c : cases) {
      Shot s;
      s.spec = board::parse_board_spec(board);
      s.camera.lens = synth::DivisionLens{-0.25};
      s.coverage = 0.6;
      s.effects.blur_sigma = c.blur;
      s.effects.jpeg_quality = c.jpeg;
      s.effects.light_ramp = c.ramp;
      s.effects.motion_blur_length = c.motion;
      s.effects.motion_blur_angle = 0.4;
      s.occlusion.fraction = c.occluded;
      const BoardCalibration r = calibrate(s);
      SCOPED_TRACE(testing::Message() << board << ", " << c.name);
      EXPECT_NEAR(r.calibration.alpha, -0.25, 0.002);
      EXPECT_LE(std::abs(r.calibration.alpha + 0.25), 3.0 * r.calibration.alpha_sigma + 2e-4);
      EXPECT_GE(r.calibration.lines, 2 * (s.spec.rows + s.spec.cols) - (c.occluded > 0.0 ? 4 : 0));
    }
}

// A frame whose edges are wider than 3 px (blur 4 px: far out of focus, or swept during
// the exposure) is not kept, although its lines are found; the same view at a blur of
// 1.5 px is.
TEST(BoardCalibrator, FramesBlurredBeyondTheLimitAreNotKept) {
  Shot s;
  s.camera.lens = synth::DivisionLens{-0.2};
  s.coverage = 0.9;
  s.effects.blur_sigma = 4.0;
  BoardCalibrator calibrator(s.spec);
  const FrameObservation blurred = calibrator.add_frame(render(s).image);
  EXPECT_FALSE(blurred.lines.empty());
  EXPECT_GT(blurred.edge_width_px, 3.0);
  EXPECT_TRUE(blurred.blurred);
  EXPECT_FALSE(blurred.kept);
  s.effects.blur_sigma = 1.5;
  const FrameObservation& sharp = calibrator.add_frame(render(s).image);
  EXPECT_LT(sharp.edge_width_px, 2.0);
  EXPECT_FALSE(sharp.blurred);
  EXPECT_TRUE(sharp.kept);
}

// Sampled edge points lie on the true distorted board lines: the distance of each point
// to the exact circle of its line (Sec. 4.2, from the renderer's forward truth) is
// small and unbiased.
TEST(BoardCalibrator, EdgePointsLieOnTheTrueArcs) {
  Shot s;
  const double alpha = -0.3;
  s.camera.lens = synth::DivisionLens{alpha};
  const synth::BoardRendering rendering = render(s);
  BoardCalibrator calibrator(s.spec);
  const FrameObservation& frame = calibrator.add_frame(rendering.image);
  const board::Board board(s.spec);
  const model::Normalization norm = s.camera.normalization();
  double sum = 0.0, sum_sq = 0.0;
  int count = 0;
  for (const auto& line : frame.lines) {
    const auto& b = board.lines()[static_cast<std::size_t>(line.board_line)];
    const auto truth = std::find_if(rendering.truth.lines.begin(), rendering.truth.lines.end(), [&](const auto& t) {
      return t.axis == b.axis && t.index == b.index && t.far_edge == b.far_edge;
    });
    ASSERT_NE(truth, rendering.truth.lines.end());
    for (const Vec2& p : line.points) {
      const auto d = model::signed_distance_to_distorted_line(truth->image.scene_line, alpha, norm.to_normalized(p));
      ASSERT_TRUE(d.has_value());
      const double px = *d * norm.pixels_per_unit();
      sum += px;
      sum_sq += px * px;
      ++count;
    }
  }
  ASSERT_GT(count, 2000);
  EXPECT_LT(std::sqrt(sum_sq / count), 0.1);
  // Signs differ between lines (dark side); per-line bias shows in |mean| over all lines.
  EXPECT_LT(std::abs(sum / count), 0.03);
}

TEST(BoardCalibrator, EstimatesTheDistortionCenterWhenAsked) {
  Shot s;
  s.camera.lens = synth::DivisionLens{-0.35};
  s.camera.center_offset_px = Vec2(9.0, -6.0);
  s.coverage = 0.95;
  BoardCalibrator with_center(s.spec, {.estimate_center = true});
  BoardCalibrator without(s.spec);
  const cv::Mat image = render(s).image;
  with_center.add_frame(image);
  without.add_frame(image);
  const BoardCalibration a = with_center.solve();
  const BoardCalibration b = without.solve();
  EXPECT_NEAR(a.calibration.center_px.x(), 9.0, 2.0);
  EXPECT_NEAR(a.calibration.center_px.y(), -6.0, 2.0);
  EXPECT_NEAR(a.calibration.alpha, -0.35, 0.002);
  EXPECT_EQ(b.calibration.center_px, Vec2::Zero());
  EXPECT_LT(a.after.rms_px, b.after.rms_px);
}

TEST(BoardCalibrator, IteratedModelFitsAnIteratedLens_Eq34) {
  Shot s;
  s.camera.lens = synth::IteratedLens{-0.3, 0.12};
  s.coverage = 0.95;
  const BoardCalibration r = calibrate(s, {.iterated = true});
  EXPECT_EQ(r.calibration.model, LensModel::iterated2);
  EXPECT_NEAR(r.calibration.alpha1, -0.3, 0.01);
  EXPECT_NEAR(r.calibration.alpha2, 0.12, 0.02);
  EXPECT_LE(r.after.rms_px, 0.1);
}

// Model mismatch (Brown k1, k2): the best one-parameter fit is reported with its real,
// larger residual, not a straightness it does not reach.
TEST(BoardCalibrator, BrownLensMismatchShowsInTheResidual) {
  Shot s;
  s.camera.lens = synth::BrownLens{-0.3, -0.1};
  s.coverage = 0.95;
  const BoardCalibration brown = calibrate(s);
  s.camera.lens = synth::DivisionLens{brown.calibration.alpha};
  const BoardCalibration division = calibrate(s);
  EXPECT_GT(brown.after.rms_px, 1.5 * division.after.rms_px);
  EXPECT_LT(brown.after.rms_px, brown.before.rms_px);
}

TEST(BoardCalibrator, SeveralFramesAddCoverage) {
  Shot left;
  left.camera.lens = synth::DivisionLens{-0.2};
  left.coverage = 0.5;
  left.yaw = 0.5;  // turned: the board's image moves sideways
  Shot right = left;
  right.yaw = -0.5;
  BoardCalibrator calibrator(left.spec);
  const cv::Mat a = render(left).image;
  EXPECT_TRUE(calibrator.add_frame(a).kept);
  const double one = calibrator.coverage();
  EXPECT_FALSE(calibrator.add_frame(a).kept);  // the same view adds nothing
  const std::size_t first_lines = calibrator.frames()[0].lines.size();
  EXPECT_TRUE(calibrator.add_frame(render(right).image).kept);
  EXPECT_GT(calibrator.coverage(), one);
  const BoardCalibration r = calibrator.solve();
  EXPECT_EQ(r.calibration.frames, 2);
  EXPECT_EQ(r.calibration.lines, static_cast<int>(first_lines + calibrator.frames()[2].lines.size()));
  EXPECT_GT(r.calibration.lines, 40);
  EXPECT_NEAR(r.calibration.alpha, -0.2, 0.002);
}

TEST(BoardCalibrator, RefusesWithoutABoard) {
  BoardCalibrator calibrator(board::parse_board_spec("kalibr:6x6:0.088:0.3"));
  calibrator.add_frame(cv::Mat(360, 640, CV_8UC1, cv::Scalar(128)));
  expect_error([&] { calibrator.solve(); }, "no board found");
  expect_error([&] { calibrator.add_frame(cv::Mat(100, 100, CV_8UC1, cv::Scalar(0))); }, "640x360");
  expect_error([&] { calibrator.add_frame(cv::Mat(360, 640, CV_8UC3)); }, "grey");
}

TEST(BoardCalibrator, RefusesTheWrongBoard) {
  // Tags of the standard style are not Kalibr tags (a 1-cell border).
  Shot s;
  s.spec = board::parse_board_spec("tags:4x5:0.08:0.3");
  s.camera.width = 640;
  s.camera.height = 360;
  const cv::Mat image = render(s).image;
  BoardCalibrator calibrator(board::parse_board_spec("kalibr:4x5:0.08:0.3"));
  calibrator.add_frame(image);
  expect_error([&] { calibrator.solve(); }, "no board found");
}

TEST(BoardCalibrator, RefusesLinesTooStraightAndReportsTheSigma) {
  // A small board at the center of an undistorted camera: its lines barely feel alpha.
  Shot s;
  s.spec = board::parse_board_spec("tags:2x2:0.08:0.3");
  s.camera.width = 640;
  s.camera.height = 360;
  s.coverage = 0.2;  // cells of about 3 px
  s.yaw = s.pitch = s.roll = 0.0;
  expect_error([&] { calibrate(s, {.max_alpha_sigma = 0.002}); }, "too straight to constrain alpha: expected sigma");
}

TEST(BoardCalibrator, RefusesTooFewLines) {
  Shot s;
  s.spec = board::parse_board_spec("tags:1x1:0.08:0.3");
  s.camera.width = 640;
  s.camera.height = 360;
  s.coverage = 0.5;
  expect_error([&] { calibrate(s, {.min_lines = 5}); }, "too few board lines: 4");
}

}  // namespace
}  // namespace divcam::calib
