// Rendered rails against their truth: the ridge of every rail head measured in the image
// (the centroid of its brightness along pixel rows) must follow the forward projection of
// the head's edges (Eq. 2, Eq. 6, Eq. 1); the truth's scene lines must give the track
// distance through the cross-ratio (Eq. 26).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "divcam/core/error.hpp"
#include "divcam/synth/rails_scene.hpp"

namespace divcam::synth {
namespace {

// The column where the world line p + y e_y crosses image row v (by bisection along y over
// the visible part, where the row is monotonic in y); nullopt if it does not.
std::optional<double> column_at_row(const Camera& camera, const Vec3& p, double v) {
  double near = 0.2, far = 2000.0;
  while (near < far && !camera.project(p + near * Vec3::UnitY())) near *= 1.1;  // outside the lens's domain
  const auto a = camera.project(p + near * Vec3::UnitY()), b = camera.project(p + far * Vec3::UnitY());
  if (!a || !b || (a->y() - v) * (b->y() - v) > 0) return std::nullopt;
  const bool rising = b->y() > a->y();
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (near + far);
    const auto m = camera.project(p + mid * Vec3::UnitY());
    if (!m) return std::nullopt;
    ((m->y() < v) == rising ? near : far) = mid;
  }
  return camera.project(p + near * Vec3::UnitY())->x();
}

struct RidgeStats {
  int rows = 0;
  double rms = 0.0, worst = 0.0;
};

// Along rows where the head is at least 2 px wide, compares the brightness centroid with
// the mid point of the projected head edges.
RidgeStats measure_ridges(const RailsRendering& r, const RailsLook& look) {
  const Camera& camera = r.truth.camera;
  const double bg = 255.0 * look.ballast, top = 255.0 * look.rail_top;
  RidgeStats stats;
  double sum_squares = 0.0;
  for (const RailTruth& rail : r.truth.rails) {
    const double half = 0.5 * r.truth.spec.head_width;
    const Vec3 p = rail.point - rail.point.y() * Vec3::UnitY();
    for (int v = 0; v < camera.height; v += 3) {
      const auto left = column_at_row(camera, p - Vec3(half, 0, 0), v);
      const auto right = column_at_row(camera, p + Vec3(half, 0, 0), v);
      if (!left || !right || std::abs(*right - *left) < 2.0) continue;
      const int lo = static_cast<int>(std::floor(std::min(*left, *right))) - 4;
      const int hi = static_cast<int>(std::ceil(std::max(*left, *right))) + 4;
      if (lo < 0 || hi >= camera.width) continue;
      double mass = 0.0, moment = 0.0;
      for (int u = lo; u <= hi; ++u) {
        const double excess = (r.image.at<std::uint8_t>(v, u) - bg) / (top - bg);
        mass += excess;
        moment += u * excess;
      }
      const double error = moment / mass - 0.5 * (*left + *right);
      EXPECT_NEAR(mass, std::abs(*right - *left), 0.2) << "head width in row " << v;  // ~4 sigma of 8x8 jitter
      sum_squares += error * error;
      stats.worst = std::max(stats.worst, std::abs(error));
      ++stats.rows;
    }
  }
  stats.rms = std::sqrt(sum_squares / std::max(stats.rows, 1));
  return stats;
}

TEST(RenderRails, RidgesFollowTheForwardProjectedRailHeads) {
  RailsLook plain;  // flat shading, so only the heads stand out
  plain.ballast_texture = 0.0f;
  plain.sleeper = plain.ballast;
  plain.rail_side = plain.ballast;
  plain.sky_zenith = plain.sky_horizon;
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> alpha(-0.3, 0.1), distance(3.5, 6.0), jitter(-0.05, 0.05);
  for (int i = 0; i < 4; ++i) {
    Camera camera;
    camera.width = 960;
    camera.height = 540;
    camera.lens = DivisionLens{alpha(rng)};
    RailsSpec spec;
    spec.track_distance = distance(rng);
    RailsView view = i % 2 ? RailsView::pole() : RailsView::cab();
    view.yaw += jitter(rng);
    view.roll += jitter(rng);
    RenderOptions options;
    options.supersampling = 8;
    const RailsRendering r = render_rails(camera, spec, view, {}, options, plain);
    const RidgeStats stats = measure_ridges(r, plain);
    EXPECT_GT(stats.rows, 100);
    EXPECT_LT(stats.rms, 0.03) << (i % 2 ? "pole" : "cab") << " view";
    EXPECT_LT(stats.worst, 0.1) << (i % 2 ? "pole" : "cab") << " view";
  }
}

TEST(RailsTruth, SceneLinesGiveTheTrackDistanceByTheCrossRatio) {
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> distance(3.0, 12.0), alpha(-0.4, 0.2), eta(-0.3, 0.3);
  for (int i = 0; i < 100; ++i) {
    Camera camera;
    camera.lens = DivisionLens{alpha(rng)};
    RailsSpec spec;
    spec.track_distance = distance(rng);
    const RailsTruth truth = rails_truth(camera, spec, i % 2 ? RailsView::pole() : RailsView::cab());
    // Cut the four scene lines with an arbitrary scene-plane row eta = const (Eq. 26 holds
    // for any transversal, by projective invariance).
    const double row = eta(rng);
    std::array<double, 4> s;
    for (int k = 0; k < 4; ++k) {
      const Vec3& l = truth.rails[k].centre.scene_line;
      s[k] = -(l.y() * row + l.z()) / l.x();
    }
    const double q = (s[2] - s[0]) * (s[3] - s[1]) / ((s[1] - s[0]) * (s[3] - s[2]));
    EXPECT_NEAR(std::sqrt(q) * spec.gauge, spec.track_distance, 1e-9 * spec.track_distance);
  }
}

TEST(RailsTruth, CabViewSeesTheVanishingPointAndThePoleViewLooksDown) {
  Camera camera;
  camera.lens = DivisionLens{-0.2};
  const RailsTruth cab = rails_truth(camera, RailsSpec{}, RailsView::cab());
  ASSERT_TRUE(cab.vanishing_point_px.has_value());
  EXPECT_GT(cab.vanishing_point_px->x(), 0.0);
  EXPECT_LT(cab.vanishing_point_px->x(), camera.width);
  EXPECT_GT(cab.vanishing_point_px->y(), 0.0);
  EXPECT_LT(cab.vanishing_point_px->y(), camera.height / 2.0);
  const RailsTruth pole = rails_truth(camera, RailsSpec{}, RailsView::pole());
  EXPECT_GT(pole.camera.centre().z(), 5.0);
  // Looking down: the optical axis meets the ground.
  EXPECT_LT((pole.camera.pose.R.transpose() * Vec3::UnitZ()).z(), -0.5);
}

TEST(RailsSpec, RejectsImpossibleTracks) {
  RailsSpec spec;
  spec.track_distance = 2.0;  // sleepers of 2.6 m would overlap
  EXPECT_THROW(spec.validate(), Error);
  spec = RailsSpec{};
  spec.gauge = std::nan("");
  EXPECT_THROW(spec.validate(), Error);
  spec = RailsSpec{};
  spec.head_width = 0.0;
  EXPECT_THROW(spec.validate(), Error);
}

}  // namespace
}  // namespace divcam::synth
