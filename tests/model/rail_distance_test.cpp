// Eq. 26-28: the distance of two parallel tracks from the four rail circle centers, on
// real 3D scenes (rail_scene.hpp), with its first-order uncertainty.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <vector>

#include "divcam/core/error.hpp"
#include "divcam/model/arc_fit.hpp"
#include "divcam/model/circle.hpp"
#include "divcam/model/rail_distance.hpp"
#include "rail_scene.hpp"

namespace divcam::model {
namespace {

using testing::RailScene;
using testing::random_rail_scene;
using testing::RandomGeometry;

std::array<Vec3, 4> rail_centers(const RailScene& scene, double alpha) {
  std::array<Vec3, 4> centers;
  for (int k = 0; k < 4; ++k) centers[k] = circle_center_of_line(scene.rail_line(k), alpha);
  return centers;
}

TEST(RailDistance, Eq28RecoversTheTrackDistanceForRandomCameraPoses) {
  RandomGeometry random(28);
  for (int trial = 0; trial < 2000; ++trial) {
    const RailScene scene = random_rail_scene(random);
    const double alpha = random.alpha(0.01, 0.5);
    const RailDistance result = rail_distance(rail_centers(scene, alpha), scene.gauge);
    ASSERT_TRUE(result.ok()) << to_string(result.status);
    EXPECT_NEAR(result.distance, scene.distance, 1e-9 * scene.distance);
    EXPECT_NEAR(result.q, std::pow(scene.distance / scene.gauge, 2.0), 1e-9 * result.q);  // Eq. 26
    EXPECT_LT(result.collinearity, 1e-12);  // parallel rails: concurrent scene lines
  }
}

TEST(RailDistance, Eq28HoldsForRailsWhoseCentersAreFarAway) {
  // A camera right above rail k, looking straight along it: that rail's image passes
  // (almost) through the image center and its circle center runs off to infinity.
  RandomGeometry random(280);
  double farthest = 0.0;
  for (int trial = 0; trial < 400; ++trial) {
    RailScene scene;
    scene.distance = random.uniform(3.4, 6.0);
    scene.focal = random.uniform(0.6, 2.0);
    const int k = trial % 4;
    const double offset = trial % 5 == 0 ? 0.0 : std::pow(10.0, random.uniform(-9.0, -4.0));
    scene.x0 = -(scene.rail_x(k) - scene.x0) - offset;  // rail k at X = -offset
    const double pitch = random.uniform(0.05, 0.6);
    scene.rotation.col(0) = Vec3::UnitX();
    scene.rotation.col(1) = Vec3(0.0, -std::sin(pitch), -std::cos(pitch));
    scene.rotation.col(2) = Vec3(0.0, std::cos(pitch), -std::sin(pitch));
    scene.camera = Vec3(0.0, 0.0, random.uniform(1.5, 6.0));
    const double alpha = random.alpha(0.01, 0.5);
    const auto centers = rail_centers(scene, alpha);
    const auto circle = circle_of_center(centers[k], alpha);
    farthest = std::max(farthest, circle ? circle->center.norm() : INFINITY);
    const RailDistance result = rail_distance(centers, scene.gauge);
    ASSERT_TRUE(result.ok()) << to_string(result.status);
    EXPECT_NEAR(result.distance, scene.distance, 1e-9 * scene.distance);
  }
  EXPECT_GT(farthest, 1e5);
}

TEST(RailDistance, Eq23SceneLinesGiveTheSameDistanceAlsoForAlphaZero) {
  RandomGeometry random(23);
  for (int trial = 0; trial < 500; ++trial) {
    const RailScene scene = random_rail_scene(random);
    std::array<Vec3, 4> lines;
    for (int k = 0; k < 4; ++k) lines[k] = scene.rail_line(k);
    const RailDistance from_lines = rail_distance(lines, scene.gauge);
    ASSERT_TRUE(from_lines.ok());
    EXPECT_NEAR(from_lines.distance, scene.distance, 1e-9 * scene.distance);
    // alpha = 0: the centers (n, 0) are the lines projected from (0, 0, 1) onto the line
    // at infinity, a central projection that keeps the cross-ratio.
    const RailDistance at_infinity = rail_distance(rail_centers(scene, 0.0), scene.gauge);
    ASSERT_TRUE(at_infinity.ok());
    EXPECT_NEAR(at_infinity.distance, scene.distance, 1e-9 * scene.distance);
  }
  // Looking straight down, the rail images are parallel: their normals, so the centers at
  // infinity for alpha = 0, coincide, while the lines still give the distance.
  RailScene down;
  down.rotation.col(1) = -Vec3::UnitY();
  down.rotation.col(2) = -Vec3::UnitZ();
  std::array<Vec3, 4> lines;
  for (int k = 0; k < 4; ++k) lines[k] = down.rail_line(k);
  EXPECT_NEAR(rail_distance(lines, down.gauge).distance, down.distance, 1e-12);
  EXPECT_EQ(rail_distance(rail_centers(down, 0.0), down.gauge).status, RailDistance::Status::degenerate);
}

TEST(RailDistance, Eq28FromNoisyArcFitsIsWithinItsSigma) {
  // End to end: noisy distorted rail edge points -> constrained arc fits with covariance
  // -> Eq. 28 with sigma. The z-scores of the distance must have unit spread.
  RandomGeometry random(2828);
  const double pixel = 1.0 / 734.4;  // normalised units per pixel at 1280x720 (Eq. 1)
  std::vector<double> z;
  for (int trial = 0; z.size() < 300 && trial < 3000; ++trial) {
    const RailScene scene = random_rail_scene(random);
    const DivisionModel lens(random.uniform(-0.4, 0.1));
    std::array<Vec3, 4> centers;
    std::array<Mat3, 4> covariances;
    bool visible = true;
    for (int k = 0; k < 4 && visible; ++k) {
      auto points = scene.rail_points(k, lens, 150);
      if (points.size() < 30) {
        visible = false;
        break;
      }
      for (auto& p : points) p += Vec2(random.normal(0.5 * pixel), random.normal(0.5 * pixel));
      const auto fit = fit_arc(points, lens.alpha());
      ASSERT_TRUE(fit.has_value());
      centers[k] = fit->center;
      covariances[k] = fit->center_covariance;
    }
    if (!visible) continue;
    const RailDistance result = rail_distance(centers, covariances, scene.gauge);
    ASSERT_TRUE(result.ok()) << to_string(result.status);
    ASSERT_GT(result.sigma, 0.0);
    z.push_back((result.distance - scene.distance) / result.sigma);
  }
  ASSERT_GE(z.size(), 300u);
  double mean = 0.0, square = 0.0;
  for (double v : z) {
    mean += v / z.size();
    square += v * v / z.size();
  }
  EXPECT_LT(std::abs(mean), 0.2);
  EXPECT_NEAR(std::sqrt(square - mean * mean), 1.0, 0.15);
}

TEST(RailDistance, SigmaMatchesMonteCarloOfGaussianCenters) {
  // First-order propagation of a 3x3 covariance per homogeneous center (Eq. 27-28), for
  // either way of making the centers collinear, sampled with the same estimator.
  for (const Collinear collinear : {Collinear::orthogonal, Collinear::most_likely}) {
    RandomGeometry random(2829);
    for (int scene_index = 0; scene_index < 3; ++scene_index) {
      const RailScene scene = random_rail_scene(random);
      const double alpha = random.alpha(0.05, 0.5);
      std::array<Vec3, 4> centers = rail_centers(scene, alpha);
      std::array<Mat3, 4> covariances;
      for (int k = 0; k < 4; ++k) {
        centers[k].normalize();
        covariances[k] = random.covariance(1e-9, 1e-8);
      }
      const RailDistance exact = rail_distance(centers, covariances, scene.gauge, collinear);
      ASSERT_TRUE(exact.ok());
      std::array<Mat3, 4> roots;  // Cholesky factors: root root^T = covariance
      for (int k = 0; k < 4; ++k) roots[k] = Eigen::LLT<Mat3>(covariances[k]).matrixL();
      std::vector<double> samples;
      for (int i = 0; i < 3000; ++i) {
        std::array<Vec3, 4> noisy;
        for (int k = 0; k < 4; ++k) {
          noisy[k] = centers[k] + roots[k] * Vec3(random.normal(), random.normal(), random.normal());
        }
        const RailDistance r = rail_distance(noisy, covariances, scene.gauge, collinear);
        ASSERT_TRUE(r.ok());
        samples.push_back(r.distance);
      }
      double mean = 0.0, square = 0.0;
      for (double v : samples) {
        mean += v / samples.size();
        square += v * v / samples.size();
      }
      EXPECT_NEAR(std::sqrt(square - mean * mean), exact.sigma, 0.08 * exact.sigma)
          << (collinear == Collinear::orthogonal ? "orthogonal" : "most likely") << ", scene " << scene_index;
    }
  }
}

// Measured centers are never collinear. A rail seen only over a short piece (at the
// image's edge, behind a fence) has a well-known point, its piece's middle, and a poorly
// known direction. Moved onto the common line along its covariance it turns about that
// point to meet the others; moved orthogonally (Collinear::orthogonal), it also shifts, and
// turns the line the others are moved to. The most likely projection is the more accurate,
// and its sigma still describes its error.
TEST(RailDistance, APoorlyKnownRailGivesWayToTheOthers) {
  RandomGeometry random(2831);
  const double pixel = 1.0 / 734.4;  // normalised units per pixel at 1280x720 (Eq. 1)
  double likely = 0.0, orthogonal = 0.0;
  std::vector<double> z;
  for (int trial = 0; z.size() < 300 && trial < 3000; ++trial) {
    const RailScene scene = random_rail_scene(random);
    const DivisionModel lens(random.uniform(-0.4, 0.1));
    const int poor = trial % 4;
    std::array<Vec3, 4> centers;
    std::array<Mat3, 4> covariances;
    bool visible = true;
    for (int k = 0; k < 4 && visible; ++k) {
      auto points = scene.rail_points(k, lens, 150);
      if (k == poor) points.resize(points.size() / 5);  // a fifth of the rail
      visible = points.size() >= 20;
      if (!visible) break;
      for (auto& p : points) p += Vec2(random.normal(pixel), random.normal(pixel));
      const auto fit = fit_arc(points, lens.alpha());
      ASSERT_TRUE(fit.has_value());
      centers[k] = fit->center;
      covariances[k] = fit->center_covariance;
    }
    if (!visible) continue;
    const RailDistance w = rail_distance(centers, covariances, scene.gauge), u = rail_distance(centers, scene.gauge);
    if (!w.ok() || !u.ok()) continue;
    likely += std::pow(w.distance - scene.distance, 2);
    orthogonal += std::pow(u.distance - scene.distance, 2);
    z.push_back((w.distance - scene.distance) / w.sigma);
  }
  ASSERT_GE(z.size(), 300u);
  EXPECT_LT(std::sqrt(likely), 0.6 * std::sqrt(orthogonal));
  double square = 0.0;
  for (double v : z) square += v * v / z.size();
  EXPECT_NEAR(std::sqrt(square), 1.0, 0.15);
}

TEST(RailDistance, SigmaIgnoresTheScaleOfHomogeneousCenters) {
  RandomGeometry random(2830);
  const RailScene scene = random_rail_scene(random);
  std::array<Vec3, 4> centers = rail_centers(scene, -0.2);
  std::array<Mat3, 4> covariances;
  for (int k = 0; k < 4; ++k) covariances[k] = random.covariance(1e-8, 1e-7) * centers[k].squaredNorm();
  const RailDistance reference = rail_distance(centers, covariances, scene.gauge);
  for (int k = 0; k < 4; ++k) {
    const double scale = random.uniform(-1e3, 1e3);
    centers[k] *= scale;
    covariances[k] *= scale * scale;
    // Spread along the center itself is a change of scale: it must not count.
    covariances[k] += 1e3 * centers[k] * centers[k].transpose();
  }
  const RailDistance scaled = rail_distance(centers, covariances, scene.gauge);
  EXPECT_NEAR(scaled.distance, reference.distance, 1e-12 * reference.distance);
  EXPECT_NEAR(scaled.sigma, reference.sigma, 1e-6 * reference.sigma);
}

TEST(RailDistance, Eq27NonPositiveQIsFlagged) {
  // Rails 3 and 4 swapped: q = -(d^2 - g^2)/g^2 < 0 (Eq. 26 with the wrong order).
  RandomGeometry random(27);
  for (int trial = 0; trial < 100; ++trial) {
    const RailScene scene = random_rail_scene(random);
    auto centers = rail_centers(scene, 0.1);
    std::swap(centers[2], centers[3]);
    const RailDistance result = rail_distance(centers, scene.gauge);
    EXPECT_EQ(result.status, RailDistance::Status::non_positive_q);
    EXPECT_FALSE(result.ok());
    const double d = scene.distance, g = scene.gauge;
    EXPECT_NEAR(result.q, -(d * d - g * g) / (g * g), 1e-9 * d * d);
  }
}

TEST(RailDistance, DegenerateInputIsFlaggedAndBadGaugeThrows) {
  RandomGeometry random(270);
  const RailScene scene = random_rail_scene(random);
  const auto good = rail_centers(scene, -0.1);
  // Any two rails on one circle: q would be 0, 1 or infinite by coincidence.
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) {
      auto same = good;
      same[j] = -3.0 * same[i];
      EXPECT_EQ(rail_distance(same, 1.5).status, RailDistance::Status::degenerate) << i << " " << j;
    }
  }
  auto zero = good;
  zero[1] = Vec3::Zero();
  EXPECT_EQ(rail_distance(zero, 1.5).status, RailDistance::Status::degenerate);
  auto nan = good;
  nan[2].x() = NAN;
  EXPECT_EQ(rail_distance(nan, 1.5).status, RailDistance::Status::degenerate);
  EXPECT_THROW(rail_distance(good, 0.0), Error);
  EXPECT_THROW(rail_distance(good, -1.5), Error);
  EXPECT_THROW(rail_distance(good, NAN), Error);
  std::array<Mat3, 4> covariances{Mat3::Identity(), Mat3::Identity(), Mat3::Identity(), Mat3::Identity()};
  covariances[2](0, 0) = INFINITY;
  EXPECT_THROW(rail_distance(good, covariances, 1.5), Error);
  EXPECT_STRNE(to_string(RailDistance::Status::degenerate), to_string(RailDistance::Status::non_positive_q));
}

}  // namespace
}  // namespace divcam::model
