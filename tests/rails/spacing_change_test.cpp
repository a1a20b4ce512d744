// spacing_change on the exact images of ground lines (no rendering): parallel tracks, tracks
// that converge or diverge by a known amount, a rolled camera, and the first-order sigma
// against the spread of the change under noise drawn from the lines' covariances.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <numbers>
#include <random>

#include "divcam/synth/camera.hpp"
#include "divcam/synth/image_line.hpp"
#include "divcam/synth/rails_scene.hpp"
#include "spacing_change.hpp"

namespace divcam::rails {
namespace {

using model::Vec2;
using model::Vec3;

constexpr double kGauge = 1.5;

synth::Camera cab_camera(double lateral, double roll = 0.0) {
  synth::Camera camera;  // 1280 x 720
  camera.lens = synth::DivisionLens{-0.2};
  synth::RailsView view = synth::RailsView::cab();
  view.lateral = lateral;
  view.yaw = 0.0;  // rows of the undistorted image are then ground lines across the tracks
  view.roll = roll;
  camera.pose = view.pose();
  return camera;
}

// A rail along the ground line x = x0 + slope y (z = 0) for y in [y_low, y_high]: its exact
// scene line and the pixels of its points every 5 cm that image inside the frame.
struct GroundRail {
  Rail rail;
  double y_near = 0.0, y_far = 0.0;  // the depths of its nearest and farthest imaged points
};

GroundRail ground_rail(const synth::Camera& camera, double x0, double slope, double y_low, double y_high) {
  GroundRail out;
  out.rail.line = synth::image_line(camera, Vec3(x0 + slope * y_low, y_low, 0.0),
                                    Vec3(x0 + slope * y_high, y_high, 0.0))
                      .scene_line;
  out.rail.line_covariance = 1e-10 * model::Mat3::Identity();
  out.y_near = y_high;
  out.y_far = y_low;
  for (double y = y_low; y <= y_high; y += 0.05) {
    const auto pixel = camera.project(Vec3(x0 + slope * y, y, 0.0));
    if (!pixel || pixel->x() < 0.0 || pixel->y() < 0.0 || pixel->x() > camera.width - 1.0 ||
        pixel->y() > camera.height - 1.0)
      continue;
    out.rail.points_px.push_back(*pixel);
    out.y_near = std::min(out.y_near, y);
    out.y_far = std::max(out.y_far, y);
  }
  return out;
}

// Two tracks: centers at x = 0 and `spacing` at y = 0, the right one turned so that their
// spacing grows by `rate` per metre ahead; rails one gauge apart across each track.
struct Tracks {
  std::vector<Rail> rails;
  double y_near = -1e9, y_far = 1e9;  // the depths all four rails are seen at
};

Tracks two_tracks(const synth::Camera& camera, double spacing, double rate, double y_low, double y_high) {
  Tracks tracks;
  const std::array<double, 4> x0{-kGauge / 2, kGauge / 2, spacing - kGauge / 2, spacing + kGauge / 2};
  for (int k = 0; k < 4; ++k) {
    const GroundRail g = ground_rail(camera, x0[k], k < 2 ? 0.0 : rate, y_low, y_high);
    tracks.rails.push_back(g.rail);
    tracks.y_near = std::max(tracks.y_near, g.y_near);
    tracks.y_far = std::min(tracks.y_far, g.y_far);
  }
  return tracks;
}

// The tilt (degrees, from the image rows) of the horizon: the undistorted image of a ground
// line across the tracks.
double horizon_tilt_deg(const synth::Camera& camera) {
  const Vec3 line = synth::image_line(camera, Vec3(-20.0, 60.0, 0.0), Vec3(20.0, 60.0, 0.0)).scene_line;
  double tilt = std::atan2(line.x(), -line.y()) * 180.0 / std::numbers::pi;  // direction (-b, a)
  if (tilt > 90.0) tilt -= 180.0;
  if (tilt < -90.0) tilt += 180.0;
  return tilt;
}

const model::Normalization kNorm(1280, 720);
constexpr std::array<int, 4> kOrder{0, 1, 2, 3};

TEST(SpacingChange, ParallelTracksKeepTheirSpacing) {
  const synth::Camera camera = cab_camera(0.0);
  const Tracks tracks = two_tracks(camera, 4.5, 0.0, 6.0, 60.0);
  const auto change = spacing_change(tracks.rails, kOrder, kNorm, -0.2, kGauge, 0.0);
  ASSERT_TRUE(change);
  EXPECT_NEAR(change->change_m, 0.0, 1e-6);
  EXPECT_EQ(change->spread_m(), 0.0);
}

TEST(SpacingChange, MeasuresTracksThatConvergeOrDiverge) {
  const synth::Camera camera = cab_camera(0.0);
  for (const double rate : {-0.01, 0.004, 0.02}) {
    const Tracks tracks = two_tracks(camera, 4.5, rate, 6.0, 50.0);
    // The transversals lie over the ground lines y = y_near and y = y_far.
    const double truth = rate * (tracks.y_far - tracks.y_near);
    const auto change = spacing_change(tracks.rails, kOrder, kNorm, -0.2, kGauge, 0.0);
    ASSERT_TRUE(change) << rate;
    EXPECT_NEAR(change->change_m, truth, 1e-6) << rate;
    EXPECT_GT(std::abs(truth), 0.1) << rate;
    EXPECT_NEAR(change->spread_m(), std::abs(truth) / std::sqrt(12.0), 1e-4) << rate;
  }
}

// The depth (world y) at which a track centered on x = center at y images its gauge
// `pixels` wide on the scene plane: bisection, the gauge shrinking with depth.
double depth_of_gauge(const synth::Camera& camera, double center, double rate, double pixels) {
  double low = 1.0, high = 1000.0;
  for (int i = 0; i < 60; ++i) {
    const double y = 0.5 * (low + high), x = center + rate * y;
    const auto a = camera.scene_plane(camera.pose.apply(Vec3(x - kGauge / 2, y, 0.0)));
    const auto b = camera.scene_plane(camera.pose.apply(Vec3(x + kGauge / 2, y, 0.0)));
    ((*a - *b).norm() * kNorm.pixels_per_unit() > pixels ? low : high) = y;
  }
  return low;
}

TEST(SpacingChange, StopsWhereTheHeadsImageNarrowerThanAPixel) {
  const synth::Camera camera = cab_camera(0.0);
  const double rate = 0.01;
  const Tracks tracks = two_tracks(camera, 4.5, rate, 6.0, 200.0);
  // Heads of 1 px: a gauge of kGauge / 0.07 px.
  const double limit = std::min(depth_of_gauge(camera, 0.0, 0.0, kGauge / 0.07),
                                depth_of_gauge(camera, 4.5, rate, kGauge / 0.07));
  ASSERT_LT(limit, tracks.y_far - 20.0) << "the rails reach beyond the limit";
  const auto change = spacing_change(tracks.rails, kOrder, kNorm, -0.2, kGauge, 0.0);
  ASSERT_TRUE(change);
  EXPECT_NEAR(change->change_m, rate * (limit - tracks.y_near), 0.02 * rate * (limit - tracks.y_near))
      << "limit " << limit << " m, rails seen to " << tracks.y_far << " m";
}

TEST(SpacingChange, FollowsTheRollOfTheCamera) {
  const synth::Camera camera = cab_camera(0.0, 0.05);
  const double roll_deg = horizon_tilt_deg(camera);
  ASSERT_GT(std::abs(roll_deg), 2.0);
  const Tracks parallel = two_tracks(camera, 4.5, 0.0, 6.0, 50.0);
  const auto none = spacing_change(parallel.rails, kOrder, kNorm, -0.2, kGauge, roll_deg);
  ASSERT_TRUE(none);
  EXPECT_NEAR(none->change_m, 0.0, 1e-6);
  // Converging: rows turned by the roll lie over ground lines across the tracks, so the
  // change is the ground's between the depths where the transversals meet the rails.
  const Tracks converging = two_tracks(camera, 4.5, -0.01, 6.0, 50.0);
  const auto change = spacing_change(converging.rails, kOrder, kNorm, -0.2, kGauge, roll_deg);
  ASSERT_TRUE(change);
  EXPECT_NEAR(change->change_m, -0.01 * (converging.y_far - converging.y_near), 0.01);
  // Unrolled rows cross the rails at depths that differ from rail to rail.
  const auto unrolled = spacing_change(converging.rails, kOrder, kNorm, -0.2, kGauge, 0.0);
  ASSERT_TRUE(unrolled);
  EXPECT_GT(std::abs(unrolled->change_m - change->change_m), 0.02);
}

TEST(SpacingChange, NeedsADepthAllFourRailsShare) {
  const synth::Camera camera = cab_camera(0.0);
  Tracks tracks = two_tracks(camera, 4.5, 0.0, 6.0, 12.0);
  const Tracks far = two_tracks(camera, 4.5, 0.0, 20.0, 50.0);
  tracks.rails[2] = far.rails[2];
  tracks.rails[3] = far.rails[3];
  EXPECT_FALSE(spacing_change(tracks.rails, kOrder, kNorm, -0.2, kGauge, 0.0));
  tracks.rails[0].points_px.clear();
  EXPECT_FALSE(spacing_change(tracks.rails, kOrder, kNorm, -0.2, kGauge, 0.0));
}

TEST(SpacingChange, SigmaIsTheSpreadOfTheChangeUnderTheLinesNoise) {
  const synth::Camera camera = cab_camera(0.0);
  Tracks tracks = two_tracks(camera, 4.5, -0.01, 6.0, 50.0);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  std::array<model::Mat3, 4> factor;
  for (Rail& rail : tracks.rails) {
    // A covariance of the size real fits have (1e-4 normalised units is ~0.07 px), with
    // correlated parts.
    model::Mat3 a;
    for (int i = 0; i < 9; ++i) a(i / 3, i % 3) = normal(rng);
    rail.line_covariance = 1e-8 * a * a.transpose();
  }
  for (int k = 0; k < 4; ++k) factor[k] = tracks.rails[k].line_covariance.llt().matrixL();
  const auto predicted = spacing_change(tracks.rails, kOrder, kNorm, -0.2, kGauge, 0.0);
  ASSERT_TRUE(predicted);
  ASSERT_GT(predicted->sigma_m, 1e-4);
  std::vector<Rail> noisy = tracks.rails;
  double sum = 0.0, sum2 = 0.0;
  constexpr int kDraws = 4000;
  for (int draw = 0; draw < kDraws; ++draw) {
    for (int k = 0; k < 4; ++k)
      noisy[k].line = tracks.rails[k].line + factor[k] * Vec3(normal(rng), normal(rng), normal(rng));
    const auto change = spacing_change(noisy, kOrder, kNorm, -0.2, kGauge, 0.0);
    ASSERT_TRUE(change);
    sum += change->change_m;
    sum2 += change->change_m * change->change_m;
  }
  const double mean = sum / kDraws, spread = std::sqrt(sum2 / kDraws - mean * mean);
  EXPECT_NEAR(spread, predicted->sigma_m, 0.06 * predicted->sigma_m);
  EXPECT_NEAR(mean, predicted->change_m, 4.0 * spread / std::sqrt(kDraws) + 1e-3 * spread);
}

TEST(SpacingChange, SpreadTakesOutTheChangesOwnNoise) {
  EXPECT_NEAR((SpacingChange{0.3, 0.0}.spread_m()), 0.3 / std::sqrt(12.0), 1e-12);
  EXPECT_NEAR((SpacingChange{-0.5, 0.3}.spread_m()), 0.4 / std::sqrt(12.0), 1e-12);
  EXPECT_EQ((SpacingChange{0.1, 0.2}.spread_m()), 0.0);
}

}  // namespace
}  // namespace divcam::rails
