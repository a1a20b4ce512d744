#include "divcam/rails/track_selection.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "divcam/model/cross_ratio.hpp"
#include "divcam/model/homogeneous.hpp"

namespace divcam::rails {
namespace {

// The mean of a rail's points on the scene plane (Eq. 3), homogeneous.
model::Vec3 scene_centroid(const Rail& rail, const model::Normalization& normalization, double alpha) {
  model::Vec2 sum = model::Vec2::Zero();
  for (const model::Vec2& p : rail.points_px) {
    const model::Vec3 xi = model::undistort_homogeneous(normalization.to_normalized(p), alpha);
    sum += xi.head<2>() / xi.z();
  }
  return {sum.x() / rail.points_px.size(), sum.y() / rail.points_px.size(), 1.0};
}

double angle_deg(const model::Vec3& line, const model::Vec3& other) {
  const double cosine = std::abs(line.head<2>().normalized().dot(other.head<2>().normalized()));
  return std::acos(std::min(cosine, 1.0)) * 180.0 / std::numbers::pi;
}

// TrackSelection::gauge_tilt_deg for the four lines in order across the tracks. On the
// transversal through `through` with direction t = (cos theta, sin theta), line l is met
// at the parameter s = -N / D, N = l . through, D = (a, b) . t. Equal spacings
// s2 - s1 = s4 - s3 multiplied by D1 D2 D3 D4 is a polynomial in cos and sin without
// poles (rails parallel to t); its root with the smallest |theta| by bisection.
std::optional<double> gauge_tilt_deg(const std::array<model::Vec3, 4>& lines, const model::Vec3& through) {
  auto equal_spacing = [&](double theta) {
    const model::Vec2 t(std::cos(theta), std::sin(theta));
    std::array<double, 4> n, d;
    for (int k = 0; k < 4; ++k) {
      n[k] = lines[k].dot(through);
      d[k] = lines[k].head<2>().dot(t);
    }
    return n[0] * d[1] * d[2] * d[3] - n[1] * d[0] * d[2] * d[3] - n[2] * d[0] * d[1] * d[3] + n[3] * d[0] * d[1] * d[2];
  };
  const double step = 0.25 * std::numbers::pi / 180.0, limit = 0.25 * std::numbers::pi;
  std::optional<double> best;
  // Outwards from 0 in both directions: the first sign change is the root nearest 0.
  for (const double sign : {1.0, -1.0}) {
    double low = 0.0, f_low = equal_spacing(0.0);
    for (double high = step; high <= limit + 1e-12; high += step) {
      const double f_high = equal_spacing(sign * high);
      if (f_low == 0.0 || f_low * f_high < 0.0) {
        double a = low, b = high;
        for (int i = 0; i < 40 && f_low != 0.0; ++i) {
          const double mid = 0.5 * (a + b), f_mid = equal_spacing(sign * mid);
          if (f_mid * f_low <= 0.0) {
            b = mid;
          } else {
            a = mid;
            f_low = f_mid;
          }
        }
        const double root = f_low == 0.0 ? a : 0.5 * (a + b);
        if (!best || root < std::abs(*best)) best = sign * root;
        break;
      }
      low = high;
      f_low = f_high;
    }
  }
  if (!best) return std::nullopt;
  return *best * 180.0 / std::numbers::pi;
}

// The four rails `chosen` of `rails`, with their scene centroids in the same order.
TrackSelection measure(std::span<const Rail> rails, const std::array<int, 4>& chosen,
                       const std::array<model::Vec3, 4>& centroids, double gauge_m,
                       bool* below_vanishing_point = nullptr) {
  std::array<model::Vec3, 4> lines;
  for (int k = 0; k < 4; ++k) lines[k] = rails[static_cast<std::size_t>(chosen[k])].line;
  TrackSelection result{chosen, {}, 180.0, std::nullopt};
  const auto common = model::cross_ratio_of_concurrent_lines(lines[0], lines[1], lines[2], lines[3]);
  if (!common) {
    result.distance = model::rail_distance(lines, gauge_m);
    return result;
  }
  const model::Vec3& vanishing = common->line;
  if (below_vanishing_point) {
    // A vanishing point beyond ten sensor radii says nothing about up and down.
    const bool near = std::abs(vanishing.z()) * 10.0 > vanishing.head<2>().norm();
    *below_vanishing_point = true;
    for (int k = 0; k < 4 && near; ++k)
      if (centroids[k].y() < vanishing.y() / vanishing.z())
        *below_vanishing_point = false;
  }

  // Concurrency: each rail against the line from its centroid to the vanishing point.
  model::Vec3 centroid = model::Vec3::Zero();
  result.concurrency_deg = 0.0;
  for (int k = 0; k < 4; ++k) {
    const model::Vec3& c = centroids[k];
    result.concurrency_deg = std::max(result.concurrency_deg, angle_deg(lines[k], c.cross(vanishing)));
    centroid += c / 4.0;
  }
  // Order across the tracks along the transversal through the centroid whose normal
  // points at the vanishing point.
  const model::Vec2 towards = vanishing.head<2>() - vanishing.z() * centroid.head<2>();
  const model::Vec3 transversal(towards.x(), towards.y(), -towards.dot(centroid.head<2>()));
  // Left to right in the image (the transversal's direction with a positive column part).
  model::Vec2 across(-towards.y(), towards.x());
  if (across.x() < 0.0) across = -across;
  std::array<double, 4> position;
  for (int k = 0; k < 4; ++k) {
    const model::Vec3 crossing = transversal.cross(lines[k]);
    position[k] = across.dot(crossing.head<2>() / crossing.z() - centroid.head<2>());
  }
  std::array<int, 4> order{0, 1, 2, 3};
  std::sort(order.begin(), order.end(), [&](int a, int b) { return position[a] < position[b]; });
  std::array<model::Vec3, 4> centres, ordered_lines;
  std::array<model::Mat3, 4> covariances;
  for (int k = 0; k < 4; ++k) {
    const Rail& rail = rails[static_cast<std::size_t>(chosen[order[k]])];
    result.rails[k] = chosen[order[k]];
    // The scene lines carry the cross-ratio of the centres (Eq. 23) and stay finite at alpha = 0.
    centres[k] = ordered_lines[k] = rail.line;
    covariances[k] = rail.line_covariance;
  }
  result.gauge_tilt_deg = gauge_tilt_deg(ordered_lines, centroid);
  result.distance = model::rail_distance(centres, covariances, gauge_m);
  return result;
}

}  // namespace

TrackSelection measure_tracks(std::span<const Rail> rails, const std::array<int, 4>& chosen,
                              const model::Normalization& normalization, double alpha, double gauge_m) {
  std::array<model::Vec3, 4> centroids;
  for (int k = 0; k < 4; ++k)
    centroids[k] = scene_centroid(rails[static_cast<std::size_t>(chosen[k])], normalization, alpha);
  return measure(rails, chosen, centroids, gauge_m);
}

std::optional<TrackSelection> select_tracks(std::span<const Rail> candidates, const model::Normalization& normalization,
                                            double alpha, const SelectionOptions& options) {
  std::vector<model::Vec3> centroids;
  for (const Rail& rail : candidates) centroids.push_back(scene_centroid(rail, normalization, alpha));
  const int n = static_cast<int>(candidates.size());
  std::optional<TrackSelection> best;
  std::size_t best_support = 0;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      for (int c = b + 1; c < n; ++c)
        for (int d = c + 1; d < n; ++d) {
          std::size_t support = 0;
          for (const int k : {a, b, c, d}) support += candidates[static_cast<std::size_t>(k)].points_px.size();
          if (support <= best_support) continue;
          bool below = true;
          TrackSelection selection =
              measure(candidates, {a, b, c, d}, {centroids[a], centroids[b], centroids[c], centroids[d]},
                      options.gauge_m, &below);
          if (!selection.distance.ok() || selection.concurrency_deg > options.max_concurrency_deg) continue;
          if (options.ground_below_vanishing_point && !below) continue;
          if (options.max_roll_deg < 90.0 &&
              !(selection.gauge_tilt_deg && std::abs(*selection.gauge_tilt_deg) <= options.max_roll_deg))
            continue;
          if (selection.distance.distance < options.min_distance_m || selection.distance.distance > options.max_distance_m)
            continue;
          best = selection;
          best_support = support;
        }
  return best;
}

}  // namespace divcam::rails
