// RailMeter on rendered tracks that converge or diverge (points, a crossover): Eq. 28 needs
// parallel tracks. The change of spacing the meter sees across the view must be the
// ground's, and a pair whose spacing changes gives a sigma that covers the spacings in view,
// or no distance and the flag not_parallel.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "cab_scene.hpp"
#include "divcam/rails/rail_meter.hpp"
#include "divcam/synth/rails_scene.hpp"

namespace divcam::rails {
namespace {

constexpr double kAlpha = -0.2;

struct Scene {
  synth::Camera camera = cab_camera(1280, 720, kAlpha);
  synth::RailsRendering rendering;
};

// The camera's track at x = 0 and a neighbour crossing y = 0 at 4.5 m whose spacing from it
// changes by `rate` per metre ahead.
Scene render(double rate) {
  Scene scene;
  synth::RailsSpec spec;
  spec.track_slopes = {0.0, rate};
  scene.rendering = synth::render_rails(scene.camera, spec, synth::RailsView::cab(), camera_effects(1.0, 2.0, 80));
  return scene;
}

// World y where the pixel's ray meets the plane of the rail heads.
double ground_y(const synth::RailsTruth& truth, const model::Vec2& pixel) {
  const synth::Camera& camera = truth.camera;
  const auto ray = camera.ray(pixel);
  if (!ray) return std::numeric_limits<double>::quiet_NaN();
  const model::Vec3 d = camera.pose.R.transpose() * *ray, eye = camera.center();
  return eye.y() + (truth.spec.head_height - eye.z()) / d.z() * d.y();
}

// The depths (world y) between which all four measured rails have points.
std::pair<double, double> common_depths(const Measurement& m, const synth::RailsTruth& truth) {
  double near = -std::numeric_limits<double>::infinity(), far = std::numeric_limits<double>::infinity();
  for (const Rail& rail : m.rails) {
    double low = std::numeric_limits<double>::infinity(), high = -low;
    for (const model::Vec2& p : rail.points_px) {
      const double y = ground_y(truth, p);
      low = std::min(low, y);
      high = std::max(high, y);
    }
    near = std::max(near, low);
    far = std::min(far, high);
  }
  return {near, far};
}

TEST(ConvergingTracks, TheSpacingChangeIsTheGroundsAndSigmaCoversTheSpacingsInView) {
  for (const double rate : {-0.006, 0.005}) {
    const Scene scene = render(rate);
    const Measurement m = RailMeter(scene.camera.normalization(), kAlpha).measure(scene.rendering.image);
    ASSERT_EQ(m.rails.size(), 4u) << rate << ": " << flag_text(m.flags);
    const auto [near, far] = common_depths(m, scene.rendering.truth);
    ASSERT_LT(near, far) << rate;
    const double at_near = 4.5 + rate * near, at_far = 4.5 + rate * far;
    ASSERT_TRUE(m.spacing_change_m && m.spacing_change_sigma_m) << rate;
    EXPECT_NEAR(*m.spacing_change_m, at_far - at_near, 3.0 * *m.spacing_change_sigma_m + 0.1 * std::abs(at_far - at_near))
        << rate << ": seen from y = " << near << " to " << far << " m";
    ASSERT_TRUE(m.ok) << rate << ": " << flag_text(m.flags);
    // d is one of the spacings in view, within 2 sigma.
    EXPECT_GT(m.distance_m, std::min(at_near, at_far) - 2.0 * m.sigma_m) << rate;
    EXPECT_LT(m.distance_m, std::max(at_near, at_far) + 2.0 * m.sigma_m) << rate;
  }
}

TEST(ConvergingTracks, TracksThatConvergeFastGiveNoDistanceButTheFlag) {
  for (const double rate : {-0.03, 0.04}) {
    const Scene scene = render(rate);
    const Measurement m = RailMeter(scene.camera.normalization(), kAlpha).measure(scene.rendering.image);
    EXPECT_FALSE(m.ok) << rate << ": d " << m.distance_m;
    EXPECT_EQ(m.flags, kNotParallel) << rate << ": " << flag_text(m.flags);
    ASSERT_TRUE(m.spacing_change_m) << rate;
    EXPECT_GT(*m.spacing_change_m * rate, 0.0) << rate << ": the change has the slope's sign";
  }
}

}  // namespace
}  // namespace divcam::rails
