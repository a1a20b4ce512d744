// Rendered boards against their forward-projected truth: tag corners measured in the
// image (edge_probe: area-based sub-pixel edges, fitted and intersected) must sit within
// 0.05 px of the corners the model predicts (Eq. 2, Eq. 6, Eq. 1), and edge points of
// board lines must lie on the circles of Eq. 8-10.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "divcam/board/board.hpp"
#include "divcam/model/normalization.hpp"
#include "divcam/synth/board_scene.hpp"
#include "edge_probe.hpp"

namespace divcam::synth {
namespace {

struct Scenario {
  std::string board;
  double alpha;
  double yaw, pitch, roll;
};

// Renders and measures every corner of every tag well inside the image; returns the worst
// error and counts the corners measured.
double worst_corner_error(const Scenario& s, int width, int height, int* measured) {
  const board::Board board(board::parse_board_spec(s.board));
  Camera camera;
  camera.width = width;
  camera.height = height;
  camera.c = 1.1;
  camera.lens = DivisionLens{s.alpha};
  const Pose pose = frame_board(camera, board, 0.75, s.yaw, s.pitch, s.roll);
  RenderOptions options;
  options.supersampling = 16;
  const BoardRendering r = render_board(camera, board, pose, {}, options);
  double worst = 0.0;
  *measured = 0;
  for (const TagTruth& tag : r.truth.tags) {
    if (!tag.in_image) continue;
    for (int k = 0; k < 4; ++k) {
      const Vec2 p = *tag.corners_px[k];
      if (p.x() < 40 || p.y() < 40 || p.x() > width - 40 || p.y() > height - 40) continue;
      const auto found = testing::locate_corner(r.image, p, *tag.corners_px[(k + 1) % 4],
                                                *tag.corners_px[(k + 3) % 4], r.truth.black_level,
                                                r.truth.white_level);
      if (!found) continue;
      ++*measured;
      worst = std::max(worst, (*found - p).norm());
    }
  }
  return worst;
}

TEST(RenderBoard, DefaultBoardCornersMatchForwardTruthTo005Px) {
  int measured = 0;
  const double worst = worst_corner_error({"tags:4x6:0.08:0.3", -0.25, 0.3, -0.2, 0.1}, 1280, 720, &measured);
  EXPECT_GE(measured, 80);
  EXPECT_LT(worst, 0.05);
}

TEST(RenderBoard, CornersMatchTruthOverRandomLensesPosesAndLayouts) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> alpha(-0.4, 0.15), angle(-0.45, 0.45), roll(-0.6, 0.6);
  const char* boards[] = {"tags:3x4:0.08:0.35", "kalibr:3x4:0.08:0.3", "tags:2x3:0.08:0.9:tagStandard41h12"};
  for (int i = 0; i < 6; ++i) {
    const Scenario s{boards[i % 3], alpha(rng), angle(rng), angle(rng), roll(rng)};
    int measured = 0;
    const double worst = worst_corner_error(s, 800, 600, &measured);
    EXPECT_GE(measured, 20) << s.board << " alpha " << s.alpha;
    EXPECT_LT(worst, 0.05) << s.board << " alpha " << s.alpha << " yaw " << s.yaw << " pitch " << s.pitch << " roll " << s.roll;
  }
}

// Eq. 8-10: the image of each board line is the circle with center m = p / (2 alpha) and
// r^2 = m^2 - 1/alpha. Edge points measured along every black/white segment must lie on it.
TEST(RenderBoard, BoardLinesLieOnTheCirclesOfEq8To10) {
  for (const char* text : {"tags:4x6:0.08:0.3", "kalibr:4x5:0.08:0.3"}) {
    const board::Board board(board::parse_board_spec(text));
    Camera camera;
    camera.lens = DivisionLens{-0.3};
    const Pose pose = frame_board(camera, board, 0.8, 0.25, 0.2, 0.05);
    RenderOptions options;
    options.supersampling = 16;
    const BoardRendering r = render_board(camera, board, pose, {}, options);
    const model::Normalization norm = camera.normalization();
    double sum_squares = 0.0, worst = 0.0;
    int points = 0;
    for (std::size_t i = 0; i < board.lines().size(); ++i) {
      const board::BoardLine& line = board.lines()[i];
      const ImageLine& image = r.truth.lines[i].image;
      ASSERT_TRUE(image.circle_center && image.circle_radius_squared);
      const Vec2 m = image.circle_center->head<2>() / image.circle_center->z();
      const double radius = std::sqrt(*image.circle_radius_squared);
      for (const board::EdgeSegment& segment : line.segments) {
        auto pixel = [&](double s) {
          const board::Vec2 p = line.point + s * line.direction;
          return *camera.project(pose.apply(Vec3(p.x(), p.y(), 0)));
        };
        const Vec2 a = pixel(segment.from), b = pixel(segment.to);
        if ((b - a).norm() < 20) continue;  // too short to sample clear of its ends
        for (const Vec2& p : testing::edge_points(r.image, a, b, 6.0, (b - a).norm() - 6.0, 3,
                                                  r.truth.black_level, r.truth.white_level)) {
          // Distance to the circle, in pixels (Eq. 1 scales by pixels_per_unit).
          const double d = ((norm.to_normalized(p) - m).norm() - radius) * norm.pixels_per_unit();
          sum_squares += d * d;
          worst = std::max(worst, std::abs(d));
          ++points;
        }
      }
    }
    EXPECT_GT(points, 2000) << text;
    EXPECT_LT(std::sqrt(sum_squares / points), 0.02) << text;
    EXPECT_LT(worst, 0.08) << text;
  }
}

}  // namespace
}  // namespace divcam::synth
