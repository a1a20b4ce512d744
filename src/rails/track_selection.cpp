#include "track_selection.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "divcam/core/median.hpp"
#include "divcam/model/cross_ratio.hpp"
#include "divcam/model/homogeneous.hpp"
#include "horizon.hpp"
#include "vanishing_search.hpp"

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
                       const std::array<model::Vec3, 4>& centroids, double gauge_m, model::Collinear collinear) {
  std::array<model::Vec3, 4> lines;
  for (int k = 0; k < 4; ++k) lines[k] = rails[static_cast<std::size_t>(chosen[k])].line;
  TrackSelection result{chosen, {}, 180.0, std::nullopt};
  const auto common = model::cross_ratio_of_concurrent_lines(lines[0], lines[1], lines[2], lines[3]);
  if (!common) {
    result.distance = model::rail_distance(lines, gauge_m);
    return result;
  }
  const model::Vec3& vanishing = common->line;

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
  std::array<model::Vec3, 4> centers, ordered_lines;
  std::array<model::Mat3, 4> covariances;
  for (int k = 0; k < 4; ++k) {
    const Rail& rail = rails[static_cast<std::size_t>(chosen[order[k]])];
    result.rails[k] = chosen[order[k]];
    // The scene lines carry the cross-ratio of the centers (Eq. 23) and stay finite at alpha = 0.
    centers[k] = ordered_lines[k] = rail.line;
    covariances[k] = rail.line_covariance;
  }
  result.gauge_tilt_deg = gauge_tilt_deg(ordered_lines, centroid);
  result.distance = model::rail_distance(centers, covariances, gauge_m, collinear);
  return result;
}

// Whether candidate k passes through `point` (within max_concurrency_deg, seen from its
// centroid) and, for a point near the image, lies below it (on the ground).
bool passes(std::span<const Rail> candidates, const std::vector<model::Vec3>& centroids,
            const SelectionOptions& options, const model::Vec3& point, int k) {
  const model::Vec3& c = centroids[static_cast<std::size_t>(k)];
  if (angle_deg(candidates[static_cast<std::size_t>(k)].line, c.cross(point)) > options.max_concurrency_deg) return false;
  return !options.ground_below_vanishing_point || !near_image(point) || c.y() >= point.y() / point.z();
}

// Track::position of `line` for the vanishing point `apex` (finite) and the roll, taken on
// the row `depth` below it (where the lines have their points: they meet the vanishing
// point only within the concurrency tolerance); std::nullopt for a line along the rows.
std::optional<double> lateral(const model::Vec3& line, const model::Vec2& apex, double roll_deg, double depth) {
  const Horizon turned = horizon(roll_deg);
  const model::Vec2 &level = turned.level, &down = turned.down;
  const double slope = line.head<2>().dot(level);
  if (std::abs(slope) < 1e-9) return std::nullopt;
  return -(line.head<2>().dot(apex + depth * down) + line.z()) / slope / depth;
}

// The depth below `apex` (at the roll) of the mean of `points` (scene plane, homogeneous):
// the row on which lateral() measures.
double depth_below(const model::Vec2& apex, std::span<const model::Vec3> points, double roll_deg) {
  model::Vec2 middle = model::Vec2::Zero();
  for (const model::Vec3& p : points) middle += p.head<2>() / p.z();
  // Above it for a camera mounted upside down.
  return std::max(std::abs((middle / static_cast<double>(points.size()) - apex).dot(horizon(roll_deg).down)), 1e-9);
}

// Rails are a gauge apart within a track and at least about 0.7 gauges (2.6 m - 1.5 m)
// apart between tracks, so of two lines closer than a quarter gauge one is the other's
// companion (the dark side of a polished head, a guard rail, the groove beside a tram
// rail's head): the weaker (`stronger`, rail_fit.hpp) goes from `order` (the lines across,
// with their positions). The gauge is the camera's track's width
// when known, otherwise the spacing of the two lines either side of the camera's line, for a
// camera beside the tracks the median spacing of neighbouring lines (the rails of tracks
// outnumber their companions, and the spacings between tracks are wider).
void drop_companions(std::span<const Rail> candidates, const std::vector<double>& position,
                     std::optional<double> track_width, std::vector<int>& order) {
  const auto at = [&](int k) { return position[static_cast<std::size_t>(k)]; };
  if (order.size() < 2) return;
  double gauge = track_width.value_or(0.0);
  if (!track_width) {
    std::vector<double> spacings;
    for (std::size_t i = 0; i + 1 < order.size(); ++i) {
      spacings.push_back(at(order[i + 1]) - at(order[i]));
      if (at(order[i]) <= 0.0 && 0.0 <= at(order[i + 1])) gauge = spacings.back();
    }
    if (!(gauge > 0.0)) gauge = upper_median(spacings);
  }
  if (!(gauge > 0.0)) return;
  std::vector<int> kept;
  for (const int k : order) {
    if (!kept.empty() && at(k) - at(kept.back()) < 0.25 * gauge) {
      if (!stronger(candidates[static_cast<std::size_t>(kept.back())], candidates[static_cast<std::size_t>(k)]))
        kept.back() = k;
      continue;
    }
    kept.push_back(k);
  }
  order = std::move(kept);
}

// Of all pairwise intersections, the one through which the candidates with the most
// points pass, at least four of them.
std::optional<model::Vec3> vanishing_point(std::span<const Rail> candidates, const std::vector<model::Vec3>& centroids,
                                           const SelectionOptions& options) {
  const int n = static_cast<int>(candidates.size());
  std::optional<model::Vec3> best;
  std::size_t best_support = 0;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      const model::Vec3 point =
          candidates[static_cast<std::size_t>(a)].line.cross(candidates[static_cast<std::size_t>(b)].line);
      if (!(std::abs(point.z()) * options.max_vanishing_distance > point.head<2>().norm())) continue;
      std::size_t support = 0, count = 0;
      for (int k = 0; k < n; ++k)
        if (passes(candidates, centroids, options, point, k)) {
          support += candidates[static_cast<std::size_t>(k)].points_px.size();
          ++count;
        }
      if (count >= 4 && support > best_support) {
        best_support = support;
        best = point;
      }
    }
  return best;
}

}  // namespace

TrackSelection measure_tracks(std::span<const Rail> rails, const std::array<int, 4>& chosen,
                              const model::Normalization& normalization, double alpha, double gauge_m) {
  std::array<model::Vec3, 4> centroids;
  for (int k = 0; k < 4; ++k)
    centroids[k] = scene_centroid(rails[static_cast<std::size_t>(chosen[k])], normalization, alpha);
  return measure(rails, chosen, centroids, gauge_m, model::Collinear::most_likely);
}

bool same_widths(double a, double b, double tolerance) {
  return a > 0.0 && b > 0.0 && std::abs(a - b) <= tolerance * std::min(a, b);  // false on NaN
}

namespace {

// track_widths with the four rails' scene centroids, in the selection's order.
std::optional<std::array<double, 2>> widths(std::span<const Rail> rails, const TrackSelection& selection,
                                            const std::array<model::Vec3, 4>& centroids, double roll_deg) {
  std::array<model::Vec3, 4> lines;
  for (int k = 0; k < 4; ++k) lines[k] = rails[static_cast<std::size_t>(selection.rails[k])].line;
  const auto common = model::cross_ratio_of_concurrent_lines(lines[0], lines[1], lines[2], lines[3]);
  if (!common || !(std::abs(common->line.z()) > 0.0)) return std::nullopt;
  const model::Vec2 apex = common->line.head<2>() / common->line.z();
  const double depth = depth_below(apex, centroids, roll_deg);
  std::array<double, 4> at;
  for (int k = 0; k < 4; ++k) {
    const auto position = lateral(lines[k], apex, roll_deg, depth);
    if (!position) return std::nullopt;
    at[k] = *position;
  }
  return std::array<double, 2>{at[1] - at[0], at[3] - at[2]};
}

}  // namespace

std::optional<std::array<double, 2>> track_widths(std::span<const Rail> rails, const TrackSelection& selection,
                                                  const model::Normalization& normalization, double alpha,
                                                  double roll_deg) {
  std::array<model::Vec3, 4> centroids;
  for (int k = 0; k < 4; ++k)
    centroids[k] = scene_centroid(rails[static_cast<std::size_t>(selection.rails[k])], normalization, alpha);
  return widths(rails, selection, centroids, roll_deg);
}

std::optional<model::Vec3> common_vanishing_point(std::span<const Rail> candidates,
                                                  const model::Normalization& normalization, double alpha,
                                                  const SelectionOptions& options) {
  std::vector<model::Vec3> centroids;
  for (const Rail& rail : candidates) centroids.push_back(scene_centroid(rail, normalization, alpha));
  return vanishing_point(candidates, centroids, options);
}

const TrackPair* TrackLayout::reference_pair(PairChoice choice, const std::vector<bool>& usable) const {
  const TrackPair *left = nullptr, *right = nullptr;
  for (const TrackPair& pair : pairs) {
    if (pair.right == reference) left = &pair;
    if (pair.left == reference) right = &pair;
  }
  if (choice == PairChoice::left) return left;
  if (choice == PairChoice::right) return right;
  if (!left || !right) return left ? left : right;
  const auto use = [&](const TrackPair* pair) {
    return usable.empty() || usable[static_cast<std::size_t>(pair - pairs.data())];
  };
  if (use(left) != use(right)) return use(left) ? left : right;
  return left->selection.distance.distance <= right->selection.distance.distance ? left : right;
}

std::optional<TrackLayout> find_tracks(std::span<const Rail> candidates, const model::Normalization& normalization,
                                       double alpha, const SelectionOptions& options, const LayoutPrior& prior) {
  const int n = static_cast<int>(candidates.size());
  if (n < 4) return std::nullopt;
  std::vector<model::Vec3> centroids;
  for (const Rail& rail : candidates) centroids.push_back(scene_centroid(rail, normalization, alpha));
  auto centroids_of = [&](const std::array<int, 4>& rails) {
    return std::array<model::Vec3, 4>{centroids[rails[0]], centroids[rails[1]], centroids[rails[2]], centroids[rails[3]]};
  };

  const std::optional<model::Vec3> common = vanishing_point(candidates, centroids, options);
  if (!common) return std::nullopt;
  TrackLayout layout;
  layout.vanishing_point = *common;
  const model::Vec3& vanishing = layout.vanishing_point;
  auto through = [&](const model::Vec3& point, int k) { return passes(candidates, centroids, options, point, k); };

  // Lateral positions (Track::position) at the prior's roll, on the row through the ground
  // lines' centroid; vanishing_point() keeps the point within a few sensor radii, so it is
  // finite.
  const model::Vec2 apex = vanishing.head<2>() / vanishing.z();
  const double roll = prior.roll_deg.value_or(0.0);
  std::vector<model::Vec3> on_ground;
  for (int k = 0; k < n; ++k)
    if (through(vanishing, k)) on_ground.push_back(centroids[static_cast<std::size_t>(k)]);
  const double depth = depth_below(apex, on_ground, roll);
  std::vector<double> position(static_cast<std::size_t>(n), 0.0);
  for (int k = 0; k < n; ++k) {
    const auto at = lateral(candidates[static_cast<std::size_t>(k)].line, apex, roll, depth);
    // Along the rows a line does not run on the ground towards the vanishing point.
    if (!through(vanishing, k) || !at) continue;
    layout.concurrent.push_back(k);
    position[static_cast<std::size_t>(k)] = *at;
  }
  std::sort(layout.concurrent.begin(), layout.concurrent.end(),
            [&](int a, int b) { return position[static_cast<std::size_t>(a)] < position[static_cast<std::size_t>(b)]; });
  drop_companions(candidates, position, prior.track_width, layout.concurrent);

  // Candidate tracks (p, q): positions in `concurrent`, at most one line between them.
  // With the camera's roll and its track's width known, every track must have about that
  // width, and the two tracks of a pair one width (same_widths, below): the equal-gauge test
  // of each pair and of the row of tracks.
  const bool widths_known = prior.roll_deg && prior.track_width;
  const auto& order = layout.concurrent;
  const int m = static_cast<int>(order.size());
  std::vector<Track> tracks;
  for (int p = 0; p < m; ++p)
    for (int q = p + 1; q < m && q <= p + 2; ++q) {
      const double a = position[static_cast<std::size_t>(order[p])], b = position[static_cast<std::size_t>(order[q])];
      const double width = b - a;
      if (prior.track_width && !(std::abs(width - *prior.track_width) <= prior.width_tolerance * *prior.track_width))
        continue;
      tracks.push_back({{p, q}, 0.5 * (a + b), width});
    }
  const int t = static_cast<int>(tracks.size());
  std::vector<std::optional<TrackSelection>> valid(static_cast<std::size_t>(t * t));
  std::vector<int> partners(static_cast<std::size_t>(t), 0);
  for (int i = 0; i < t; ++i)
    for (int j = 0; j < t; ++j) {
      if (tracks[i].rails[1] >= tracks[j].rails[0]) continue;  // i wholly left of j
      const std::array<int, 4> chosen{order[tracks[i].rails[0]], order[tracks[i].rails[1]], order[tracks[j].rails[0]],
                                      order[tracks[j].rails[1]]};
      const std::array<model::Vec3, 4> at = centroids_of(chosen);
      // Lines that are no rails must not be made to agree: tested as measured.
      TrackSelection selection = measure(candidates, chosen, at, options.gauge_m, model::Collinear::orthogonal);
      if (!selection.distance.ok() || selection.concurrency_deg > options.max_concurrency_deg) continue;
      if (selection.distance.distance < options.min_distance_m || selection.distance.distance > options.max_distance_m)
        continue;
      if (selection.rails != chosen) continue;  // the rails interleave on the vanishing point's transversal
      if (widths_known) {
        // Both tracks have about the camera's track's width (above), and the same width
        // about the four lines' own vanishing point, as the meter's flags measure it.
        const auto pair = widths(candidates, selection, at, *prior.roll_deg);
        if (!pair || !same_widths((*pair)[0], (*pair)[1], prior.width_ratio_tolerance)) continue;
      } else if (prior.roll_deg) {
        if (!selection.gauge_tilt_deg || std::abs(*selection.gauge_tilt_deg - *prior.roll_deg) > prior.roll_tolerance_deg)
          continue;
      } else if (options.max_roll_deg < 90.0 &&
                 !(selection.gauge_tilt_deg && std::abs(*selection.gauge_tilt_deg) <= options.max_roll_deg)) {
        continue;
      }
      valid[static_cast<std::size_t>(i * t + j)] = selection;
      ++partners[static_cast<std::size_t>(i)];
      ++partners[static_cast<std::size_t>(j)];
    }

  // The reference: a track with partners that straddles the camera's line (the most
  // partners, then the narrowest), else the one nearest that line.
  int reference = -1;
  const auto straddles = [&](int k) {
    return position[static_cast<std::size_t>(order[tracks[k].rails[0]])] <= 0.0 &&
           0.0 <= position[static_cast<std::size_t>(order[tracks[k].rails[1]])];
  };
  auto better = [&](int i, int j) {  // whether track i beats track j as the reference
    if (straddles(i) != straddles(j)) return straddles(i);
    if (!straddles(i)) return std::abs(tracks[i].position) < std::abs(tracks[j].position);
    if (partners[i] != partners[j]) return partners[i] > partners[j];
    return tracks[i].width < tracks[j].width;
  };
  for (int i = 0; i < t; ++i)
    if (partners[static_cast<std::size_t>(i)] > 0 && (reference < 0 || better(i, reference))) reference = i;
  if (reference < 0) return std::nullopt;
  for (int i = 0; i < t; ++i)
    if (partners[static_cast<std::size_t>(i)] > 0 && straddles(i)) layout.reference_widths.push_back(tracks[i].width);

  for (int k = 0; k < t; ++k)
    for (const auto& pair : {valid[static_cast<std::size_t>(k * t + reference)],
                             valid[static_cast<std::size_t>(reference * t + k)]})
      if (pair && pair->gauge_tilt_deg) {
        // The widths' ratio moves off 1 about linearly with the roll, as fast as the two
        // tracks lie apart.
        const double step = 0.5;
        const auto turned = widths(candidates, *pair, centroids_of(pair->rails), *pair->gauge_tilt_deg + step);
        const double change = turned && (*turned)[1] > 0.0 ? std::abs((*turned)[0] / (*turned)[1] - 1.0) / step : 0.0;
        const double half_width = change > 0.0 ? std::min(prior.width_tolerance / change, options.max_roll_deg)
                                               : options.max_roll_deg;
        layout.reference_rolls.push_back({*pair->gauge_tilt_deg, half_width});
      }

  // Outwards from the reference, each side's nearest track with equal gauge. The two
  // beside the reference must imply one roll; beyond them a pair that implies another ends
  // the row.
  auto nearest = [&](int current, bool leftwards) {
    int next = -1;
    for (int k = 0; k < t; ++k) {
      const bool ok = leftwards ? valid[static_cast<std::size_t>(k * t + current)].has_value()
                                : valid[static_cast<std::size_t>(current * t + k)].has_value();
      if (ok && (next < 0 || (leftwards ? tracks[k].position > tracks[next].position
                                        : tracks[k].position < tracks[next].position)))
        next = k;
    }
    return next;
  };
  auto tilt = [&](int a, int b) { return valid[static_cast<std::size_t>(a * t + b)]->gauge_tilt_deg.value_or(0.0); };
  const int first_left = nearest(reference, true), first_right = nearest(reference, false);
  // When those two disagree, the one nearer the prior's roll holds, without a prior the
  // more precise one (a decoy's line is rarely as long and straight as a rail).
  auto sigma = [&](int a, int b) { return valid[static_cast<std::size_t>(a * t + b)]->distance.sigma; };
  bool left_holds = first_left >= 0;
  if (first_left >= 0 && first_right >= 0 &&
      std::abs(tilt(first_left, reference) - tilt(reference, first_right)) > options.max_roll_spread_deg)
    left_holds = prior.roll_deg ? std::abs(tilt(first_left, reference) - *prior.roll_deg) <=
                                      std::abs(tilt(reference, first_right) - *prior.roll_deg)
                                : sigma(first_left, reference) <= sigma(reference, first_right);
  const double roll_here = left_holds ? tilt(first_left, reference) : tilt(reference, first_right);
  // A track's width at that roll (Track::width): every track beyond the reference's
  // neighbours must have the reference's, as the neighbours do by their roll.
  auto width_here = [&](int k) {
    const auto at = [&](int side) {
      return lateral(candidates[static_cast<std::size_t>(order[tracks[k].rails[side]])].line, apex, roll_here, 1.0);
    };
    const auto a = at(0), b = at(1);
    return a && b ? *b - *a : 0.0;
  };
  auto same_width = [&](int k) {
    return std::abs(width_here(k) - width_here(reference)) <= prior.width_tolerance * width_here(reference);
  };
  std::vector<int> left{reference}, right;
  for (int current = reference, next; (next = nearest(current, true)) >= 0; current = next) {
    if (!widths_known && std::abs(tilt(next, current) - roll_here) > options.max_roll_spread_deg) break;
    if (!widths_known && current != reference && !same_width(next)) break;
    left.push_back(next);
  }
  for (int current = reference, next; (next = nearest(current, false)) >= 0; current = next) {
    if (!widths_known && std::abs(tilt(current, next) - roll_here) > options.max_roll_spread_deg) break;
    if (!widths_known && current != reference && !same_width(next)) break;
    right.push_back(next);
  }
  std::vector<int> chain(left.rbegin(), left.rend());
  chain.insert(chain.end(), right.begin(), right.end());
  for (std::size_t k = 0; k < chain.size(); ++k) {
    Track track = tracks[static_cast<std::size_t>(chain[k])];
    track.rails = {order[track.rails[0]], order[track.rails[1]]};
    layout.tracks.push_back(track);
    if (chain[k] == reference) layout.reference = static_cast<int>(k);
    if (k > 0)
      layout.pairs.push_back({static_cast<int>(k) - 1, static_cast<int>(k),
                              *valid[static_cast<std::size_t>(chain[k - 1] * t + chain[k])]});
  }
  return layout;
}

}  // namespace divcam::rails
