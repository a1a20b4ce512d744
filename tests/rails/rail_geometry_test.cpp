// The rail pipeline on the model's exact geometry (no rendering): points sampled on the
// distorted images (Eq. 6) of known scene lines, with noise and clutter.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <random>

#include "divcam/model/circle.hpp"
#include "divcam/model/division.hpp"
#include "divcam/synth/rails_scene.hpp"
#include "center_hough.hpp"
#include "rail_fit.hpp"
#include "track_selection.hpp"

namespace divcam::rails {
namespace {

using model::Vec2;
using model::Vec3;

const model::Normalization kNorm(1280, 720);

// Ridge points on the distorted image of the scene line l (Eq. 6), inside the image,
// with their normals from the gradient of P(x) = l . (x, 1 + alpha x^2), Gaussian
// position noise along the normal.
std::vector<RidgePoint> points_on(const Vec3& line, double alpha, double noise_px, std::mt19937_64& rng,
                                  double t_low = -3.0, double t_high = 3.0) {
  const model::DivisionModel lens(alpha);
  std::normal_distribution<double> noise(0.0, noise_px);
  const Vec2 normal = line.head<2>().normalized();
  const Vec2 foot = -line.z() / line.head<2>().norm() * normal;
  const Vec2 along(-normal.y(), normal.x());
  std::vector<RidgePoint> points;
  for (double t = t_low; t <= t_high; t += 0.002) {
    const auto x = lens.distort(foot + t * along);
    if (!x) continue;
    const Vec2 pixel = kNorm.to_pixel(*x);
    if (pixel.x() < 0 || pixel.y() < 0 || pixel.x() > 1279 || pixel.y() > 719) continue;
    const Vec2 gradient = (line.head<2>() + 2.0 * alpha * line.z() * *x).normalized();
    points.push_back({pixel + noise(rng) * gradient, gradient, 4.0f, 50.0f});
  }
  return points;
}

double gap_to(const Vec3& fitted, const Vec3& truth) {
  // Lines compared as unit vectors up to sign.
  const Vec3 a = fitted.normalized(), b = truth.normalized();
  return std::min((a - b).norm(), (a + b).norm());
}

// A segment of a scene-plane line: the line and the range of t (foot + t along).
struct Segment {
  Vec3 line;
  double t_low, t_high;
};

// Scene-plane lines of the four rails and the sleeper edges (segments of the sleeper
// length) for a random cab or pole view.
struct Scene {
  double alpha, distance;
  std::array<Vec3, 4> rails;
  std::vector<Segment> clutter;
  Vec3 kerb;  // a ground line along the tracks, outside the left or the right one
  double vanishing_row = -1e9;  // pixel row of the rails' vanishing point
};

Scene random_scene(std::mt19937_64& rng, bool pole) {
  std::uniform_real_distribution<double> alpha(-0.35, 0.0), distance(3.5, 6.0), jitter(-1.0, 1.0);
  Scene scene{alpha(rng), distance(rng), {}, {}, Vec3::Zero()};
  synth::Camera camera;
  camera.lens = synth::DivisionLens{scene.alpha};
  synth::RailsSpec spec;
  spec.track_distance = scene.distance;
  synth::RailsView view = pole ? synth::RailsView::pole() : synth::RailsView::cab();
  view.yaw += 0.03 * jitter(rng);
  view.pitch += 0.03 * jitter(rng);
  view.height += 0.3 * jitter(rng);
  const synth::RailsTruth truth = synth::rails_truth(camera, spec, view);
  for (int k = 0; k < 4; ++k) scene.rails[k] = truth.rails[k].center.scene_line;
  if (truth.vanishing_point_px) scene.vanishing_row = truth.vanishing_point_px->y();
  camera.pose = view.pose();
  std::uniform_real_distribution<double> kerb_offset(2.5, 4.0);
  const double kerb_x = jitter(rng) < 0.0 ? spec.rail_x(0) - kerb_offset(rng) : spec.rail_x(3) + kerb_offset(rng);
  scene.kerb = synth::image_line(camera, Vec3(kerb_x, 0.0, 0.0), Vec3(kerb_x, 50.0, 0.0)).scene_line;
  for (double y = 4.0; y < 30.0; y += 2.3) {
    for (const double center : {0.0, scene.distance}) {  // a sleeper of each track
      const Vec3 a(center - 1.3, y, 0.0), b(center + 1.3, y, 0.0);
      const Vec3 l = synth::image_line(camera, a, b).scene_line;
      const Vec2 along = Vec2(-l.y(), l.x()) / l.head<2>().norm();
      const auto xa = camera.scene_plane(camera.pose.apply(a)), xb = camera.scene_plane(camera.pose.apply(b));
      if (!xa || !xb) continue;
      const double ta = along.dot(*xa), tb = along.dot(*xb);
      scene.clutter.push_back({l, std::min(ta, tb), std::max(ta, tb)});
    }
  }
  return scene;
}

// The fitted line's error against its covariance in the two directions a line can move
// (the covariance has rank 2): chi^2 with two degrees of freedom.
double line_chi2(const Rail& rail, const Vec3& truth) {
  Vec3 expected = truth / truth.head<2>().norm();
  if ((rail.line + expected).norm() < (rail.line - expected).norm()) expected = -expected;
  const Vec3 error = rail.line - expected;
  Eigen::JacobiSVD<model::Mat3> svd(rail.line_covariance, Eigen::ComputeFullU);
  double chi2 = 0.0;
  for (int k = 0; k < 2; ++k) {
    const double along = svd.matrixU().col(k).dot(error);
    chi2 += along * along / svd.singularValues()(k);
  }
  return chi2;
}

TEST(RailFit, Eq29RefinesASeedToTheExactSceneLineAndSigmaMatchesTheError) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(-0.6, 0.6), offset(-0.5, 0.5), alpha_dist(-0.35, 0.0);
  double chi2 = 0.0;
  int n = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const double alpha = alpha_dist(rng);
    const double theta = angle(rng);
    const Vec3 truth(std::cos(theta), std::sin(theta), offset(rng));
    const auto points = points_on(truth, alpha, 0.3, rng);
    ASSERT_GT(points.size(), 100u);
    RailFitter fitter(kNorm, alpha);
    const Vec3 seed = truth + Vec3(0.0, 0.002, 0.003);  // a Hough bin away
    const auto rail = fitter.refine(seed, points, fitter.normalize(points));
    ASSERT_TRUE(rail) << "trial " << trial;
    EXPECT_EQ(rail->points_px.size(), points.size()) << "a 2 px gate keeps every point of 0.3 px noise";
    EXPECT_LT(gap_to(rail->line, truth), 2e-4);
    EXPECT_NEAR(rail->rms_px, 0.3, 0.06);
    // The center is (a, b, -2 alpha c) of the line (circle.hpp, Eq. 9).
    EXPECT_LT(gap_to(rail->center, model::circle_center_of_line(rail->line, alpha)), 1e-12);
    chi2 += line_chi2(*rail, truth);
    n += 2;
  }
  // Mean chi^2 per degree of freedom near 1: the covariance is the error's, not a guess.
  EXPECT_GT(chi2 / n, 0.4);
  EXPECT_LT(chi2 / n, 2.5);
}

// Noise correlated along the rail (a moving average over 25 points, as blur and texture
// make it): n points carry the information of far fewer, and the covariance must say so.
TEST(RailFit, CorrelatedResidualsWidenTheCovarianceByTheirCorrelationTime) {
  std::mt19937_64 rng(16);
  std::normal_distribution<double> white(0.0, 1.0);
  std::uniform_real_distribution<double> angle(-0.6, 0.6), offset(-0.5, 0.5);
  RailFitOptions options;
  options.center_bias_px = 0.0;  // the noise alone
  double chi2 = 0.0;
  int n = 0;
  double effective = 0.0, points = 0.0;
  for (int trial = 0; trial < 60; ++trial) {
    const double alpha = -0.2, theta = angle(rng);
    const Vec3 truth(std::cos(theta), std::sin(theta), offset(rng));
    auto clean = points_on(truth, alpha, 0.0, rng);
    std::vector<double> e(clean.size() + 24);
    for (double& v : e) v = white(rng);
    for (std::size_t i = 0; i < clean.size(); ++i) {
      double sum = 0.0;
      for (int k = 0; k < 25; ++k) sum += e[i + k];
      clean[i].pixel += 0.3 * sum / 5.0 * clean[i].normal;  // 0.3 px after averaging
    }
    RailFitter fitter(kNorm, alpha, options);
    const auto rail = fitter.refine(truth, clean, fitter.normalize(clean));
    ASSERT_TRUE(rail) << "trial " << trial;
    effective += rail->effective_points;
    points += static_cast<double>(rail->points_px.size());
    chi2 += line_chi2(*rail, truth);
    n += 2;
  }
  // A moving average over 25 has a correlation time of 25 points.
  EXPECT_GT(points / effective, 10.0);
  EXPECT_LT(points / effective, 50.0);
  EXPECT_GT(chi2 / n, 0.3);
  EXPECT_LT(chi2 / n, 3.0) << "without the correlation time chi^2 would be ~25";
}

TEST(RailFit, RejectsASeedWithTooFewPointsOrTooShortAnArc) {
  std::mt19937_64 rng(12);
  const Vec3 truth(1.0, 0.1, 0.2);
  auto points = points_on(truth, -0.2, 0.2, rng);
  RailFitter fitter(kNorm, -0.2);
  // A seed 20 px away sees none of them.
  const Vec3 far = truth + Vec3(0, 0, 20.0 / kNorm.pixels_per_unit());
  EXPECT_FALSE(fitter.refine(far, points, fitter.normalize(points)));
  // 40 points over 30 px: enough points, too short.
  points.resize(40);
  EXPECT_FALSE(fitter.refine(truth, points, fitter.normalize(points)));
}

TEST(CenterHough, Eq32VotesPeakAtEveryRailAmongSleepersAndNoise) {
  std::mt19937_64 rng(13);
  for (int trial = 0; trial < 6; ++trial) {
    const Scene scene = random_scene(rng, trial % 2 == 1);
    std::vector<RidgePoint> points;
    for (const Vec3& l : scene.rails) {
      const auto on = points_on(l, scene.alpha, 0.3, rng);
      for (std::size_t i = 0; i < on.size(); i += 4) points.push_back(on[i]);
    }
    for (const Segment& sleeper : scene.clutter) {
      const auto on = points_on(sleeper.line, scene.alpha, 0.3, rng, sleeper.t_low, sleeper.t_high);
      for (std::size_t i = 0; i < on.size(); i += 8) points.push_back(on[i]);
    }
    std::uniform_real_distribution<double> u(0, 1279), v(0, 719), a(-M_PI, M_PI);
    for (int i = 0; i < 3000; ++i) {
      const double t = a(rng);
      points.push_back({{u(rng), v(rng)}, {std::cos(t), std::sin(t)}, 3.0f, 20.0f});
    }
    CenterHough hough(kNorm, scene.alpha);
    const auto peaks = hough.peaks(points);
    for (int k = 0; k < 4; ++k) {
      double best = 1e9;
      for (const HoughPeak& peak : peaks) best = std::min(best, gap_to(peak.line, scene.rails[k]));
      // Within two bins: 0.5 degrees in theta, 2 px in rho.
      EXPECT_LT(best, 0.02) << "trial " << trial << " rail " << k;
    }
  }
}

TEST(TrackSelection, Eq28PicksTheFourRailsAndGivesTheTrueDistance) {
  std::mt19937_64 rng(14);
  for (int trial = 0; trial < 12; ++trial) {
    const bool pole = trial % 2 == 1;
    const Scene scene = random_scene(rng, pole);
    RailFitter fitter(kNorm, scene.alpha);
    std::vector<Rail> candidates;
    std::vector<Segment> seeds(scene.clutter.begin(), scene.clutter.begin() + 8);
    for (int k = 3; k >= 0; --k) seeds.push_back({scene.rails[k], -3.0, 3.0});  // any order
    for (const Segment& seed : seeds) {
      const auto points = points_on(seed.line, scene.alpha, 0.2, rng, seed.t_low, seed.t_high);
      if (auto rail = fitter.refine(seed.line, points, fitter.normalize(points))) candidates.push_back(*rail);
    }
    ASSERT_GE(candidates.size(), 4u);
    const auto layout = find_tracks(candidates, kNorm, scene.alpha, {});
    ASSERT_TRUE(layout) << "trial " << trial;
    ASSERT_EQ(layout->tracks.size(), 2u) << "trial " << trial;
    ASSERT_EQ(layout->pairs.size(), 1u) << "trial " << trial;
    EXPECT_EQ(layout->reference, 0) << "the cab rides the left track, the pole stands beside it";
    const TrackSelection* selection = &layout->pairs[0].selection;
    ASSERT_TRUE(selection->distance.ok());
    for (int k = 0; k < 4; ++k)
      EXPECT_LT(gap_to(candidates[static_cast<std::size_t>(selection->rails[k])].line, scene.rails[k]), 1e-3)
          << "rail " << k << " in order across the tracks";
    EXPECT_NEAR(selection->distance.distance, scene.distance, 0.005) << "trial " << trial;
    EXPECT_LT(std::abs(selection->distance.distance - scene.distance), 4.0 * selection->distance.sigma + 1e-4);
    EXPECT_LT(selection->concurrency_deg, 0.05);
  }
}

// A kerb along the tracks is concurrent with the rails and may outnumber a rail's points;
// the equal gauges of the two tracks tell it from the rail it would replace. (Two kerbs
// at the same offset outside both tracks would pass as tracks of a wider gauge: no
// geometry tells those apart.)
TEST(TrackSelection, EqualGaugesRejectAKerbInARailsPlace) {
  std::mt19937_64 rng(15);
  int kerb_won_unchecked = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const Scene scene = random_scene(rng, trial % 2 == 1);
    RailFitter fitter(kNorm, scene.alpha);
    std::vector<Rail> candidates;
    std::vector<Vec3> lines(scene.rails.begin(), scene.rails.end());
    lines.push_back(scene.kerb);
    for (const Vec3& line : lines) {
      auto points = points_on(line, scene.alpha, 0.2, rng);
      std::erase_if(points, [&](const RidgePoint& p) { return p.pixel.y() < scene.vanishing_row + 5.0; });  // ground only
      if (candidates.size() >= 4) points.insert(points.end(), points.begin(), points.end());  // a kerb: more support
      if (auto rail = fitter.refine(line, points, fitter.normalize(points))) candidates.push_back(*rail);
    }
    ASSERT_EQ(candidates.size(), 5u) << "trial " << trial;
    const auto layout = find_tracks(candidates, kNorm, scene.alpha, {});
    ASSERT_TRUE(layout) << "trial " << trial;
    ASSERT_EQ(layout->pairs.size(), 1u) << "trial " << trial;
    const TrackSelection* selection = &layout->pairs[0].selection;
    EXPECT_EQ(selection->rails, (std::array<int, 4>{0, 1, 2, 3})) << "trial " << trial;
    EXPECT_NEAR(selection->distance.distance, scene.distance, 0.005) << "trial " << trial;
    ASSERT_TRUE(selection->gauge_tilt_deg);
    EXPECT_LT(std::abs(*selection->gauge_tilt_deg), 0.2) << "the scene has no roll";
    SelectionOptions unchecked;
    unchecked.max_roll_deg = 90.0;
    const auto without = find_tracks(candidates, kNorm, scene.alpha, unchecked);
    ASSERT_TRUE(without);
    if (without->pairs.size() != 1 || without->pairs[0].selection.rails != selection->rails) ++kerb_won_unchecked;
  }
  // Tracks are pairs of neighbouring lines, which keeps most kerbs out; the equal
  // gauges keep out the rest.
  EXPECT_GT(kerb_won_unchecked, 0) << "without the check the kerb's support wins in some scenes";
}


// Three tracks with the camera on the middle one, and lines along them that are not rails
// (a kerb, a platform edge): every track is found, the camera's is the reference, each
// neighbour is measured against it, and the decoys are in no track.
TEST(TrackSelection, ThreeTracksAndDecoys) {
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> alpha(-0.3, 0.0), distance(3.8, 6.0), jitter(-1.0, 1.0);
  for (int trial = 0; trial < 12; ++trial) {
    synth::Camera camera;
    camera.lens = synth::DivisionLens{alpha(rng)};
    synth::RailsView view = synth::RailsView::cab();
    view.yaw += 0.03 * jitter(rng);
    view.pitch += 0.02 * jitter(rng);
    view.height += 0.3 * jitter(rng);
    view.roll = 0.01 * jitter(rng);
    camera.pose = view.pose();
    const double left = distance(rng), right = distance(rng), gauge = 1.5;
    // Ground lines along the tracks at x (the rail heads 0.16 m above the ballast).
    std::vector<std::pair<double, double>> xs;  // (x, height)
    for (const double center : {-left, 0.0, right})
      for (const double side : {-0.5, 0.5}) xs.emplace_back(center + side * gauge, 0.16);
    const double kerb = right + gauge / 2 + 1.4 + 0.6 * jitter(rng), platform = -left - gauge / 2 - 1.6;
    xs.emplace_back(kerb, 0.12);
    xs.emplace_back(platform, 0.9);
    std::shuffle(xs.begin(), xs.end(), rng);
    const double alpha_true = std::get<synth::DivisionLens>(camera.lens).alpha;
    RailFitter fitter(kNorm, alpha_true);
    std::vector<Rail> candidates;
    std::vector<double> candidate_x;
    for (const auto& [x, z] : xs) {
      const Vec3 line = synth::image_line(camera, Vec3(x, 0.0, z), Vec3(x, 50.0, z)).scene_line;
      auto points = points_on(line, alpha_true, 0.2, rng);
      std::erase_if(points, [&](const RidgePoint& p) { return p.pixel.y() < 0.45 * 720; });  // below the horizon
      if (auto rail = fitter.refine(line, points, fitter.normalize(points))) {
        candidates.push_back(*rail);
        candidate_x.push_back(x);
      }
    }
    ASSERT_EQ(candidates.size(), 8u) << "trial " << trial;
    const auto layout = find_tracks(candidates, kNorm, alpha_true, {});
    ASSERT_TRUE(layout) << "trial " << trial;
    ASSERT_EQ(layout->tracks.size(), 3u) << "trial " << trial;
    EXPECT_EQ(layout->reference, 1) << "trial " << trial;
    const double centers[3] = {-left, 0.0, right};
    for (int k = 0; k < 3; ++k)
      for (const int index : layout->tracks[k].rails)
        EXPECT_NEAR(std::abs(candidate_x[static_cast<std::size_t>(index)] - centers[k]), gauge / 2, 1e-9)
            << "trial " << trial << " track " << k << ": a rail, not a decoy";
    ASSERT_EQ(layout->pairs.size(), 2u);
    EXPECT_NEAR(layout->pairs[0].selection.distance.distance, left, 0.005) << "trial " << trial;
    EXPECT_NEAR(layout->pairs[1].selection.distance.distance, right, 0.005) << "trial " << trial;
    EXPECT_EQ(layout->reference_pair(PairChoice::left), &layout->pairs[0]);
    EXPECT_EQ(layout->reference_pair(PairChoice::right), &layout->pairs[1]);
    EXPECT_EQ(layout->reference_pair(PairChoice::nearest), &layout->pairs[left <= right ? 0 : 1]);
    // The roll the tracks imply, as a prior, keeps them; a roll 4 degrees off does not.
    ASSERT_TRUE(layout->pairs[0].selection.gauge_tilt_deg);
    const double roll = *layout->pairs[0].selection.gauge_tilt_deg;
    EXPECT_NEAR(roll, *layout->pairs[1].selection.gauge_tilt_deg, 0.05) << "one camera roll";
    const auto kept = find_tracks(candidates, kNorm, alpha_true, {}, LayoutPrior{roll, 0.75, std::nullopt, 0.1});
    ASSERT_TRUE(kept);
    EXPECT_EQ(kept->pairs.size(), 2u);
    const auto off = find_tracks(candidates, kNorm, alpha_true, {}, LayoutPrior{roll + 4.0, 0.75, std::nullopt, 0.1});
    EXPECT_TRUE(!off || off->pairs.size() < 2 || off->tracks[1].rails != layout->tracks[1].rails) << "trial " << trial;
  }
}
}  // namespace
}  // namespace divcam::rails
