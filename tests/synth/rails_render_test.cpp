// Rendered rails against their truth: the ridge of every rail head measured in the image
// (the centroid of its brightness along pixel rows) must follow the forward projection of
// the head's edges (Eq. 2, Eq. 6, Eq. 1), and so must the decoys' edges; a curve leaves
// the image untouched before its start and moves the rails beyond it; the truth's scene
// lines must give every adjacent pair's track distance through the cross-ratio (Eq. 26).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>

#include "divcam/core/error.hpp"
#include "divcam/synth/rails_scene.hpp"

namespace divcam::synth {
namespace {

// The column where the world line p + t along crosses image row v (by bisection along t over
// the visible part, where the row is monotonic in t); nullopt if it does not.
std::optional<double> column_at_row(const Camera& camera, const Vec3& p, double v,
                                    const Vec3& along = Vec3::UnitY()) {
  double near = 0.2, far = 2000.0;
  while (near < far && !camera.project(p + near * along)) near *= 1.1;  // outside the lens's domain
  const auto a = camera.project(p + near * along), b = camera.project(p + far * along);
  if (!a || !b || (a->y() - v) * (b->y() - v) > 0) return std::nullopt;
  const bool rising = b->y() > a->y();
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (near + far);
    const auto m = camera.project(p + mid * along);
    if (!m) return std::nullopt;
    ((m->y() < v) == rising ? near : far) = mid;
  }
  return camera.project(p + near * along)->x();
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
    // The head's edges, half its width square to the rail's direction, across x.
    const double half = 0.5 * r.truth.spec.head_width / rail.direction.y();
    const Vec3& p = rail.point;
    for (int v = 0; v < camera.height; v += 3) {
      const auto left = column_at_row(camera, p - Vec3(half, 0, 0), v, rail.direction);
      const auto right = column_at_row(camera, p + Vec3(half, 0, 0), v, rail.direction);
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

// Flat shading, so that only the rail heads and the decoys stand out.
RailsLook plain_look() {
  RailsLook plain;
  plain.ballast_texture = 0.0f;
  plain.grass_texture = 0.0f;
  plain.sleeper = plain.ballast;
  plain.rail_side = plain.ballast;
  plain.sky_zenith = plain.sky_horizon;
  return plain;
}

TEST(RenderRails, RidgesFollowTheForwardProjectedRailHeads) {
  const RailsLook plain = plain_look();
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> alpha(-0.3, 0.1), distance(3.5, 6.0), jitter(-0.05, 0.05);
  for (int i = 0; i < 6; ++i) {
    Camera camera;
    camera.width = 960;
    camera.height = 540;
    camera.lens = DivisionLens{alpha(rng)};
    RailsSpec spec;
    spec.track_distance = distance(rng);
    // Then tracks that converge and diverge (far enough apart to keep their sleepers apart).
    if (i >= 4) {
      spec.track_distance = 5.0;
      spec.track_slopes = {0.01, i == 4 ? -0.03 : 0.05};
    }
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

// The track distance of the four rails' center lines by the cross-ratio (Eq. 26) on the
// scene-plane row eta = row (any transversal will do, by projective invariance).
double cross_ratio_distance(const std::array<const RailTruth*, 4>& rails, double row, double gauge) {
  std::array<double, 4> s;
  for (int k = 0; k < 4; ++k) {
    const Vec3& l = rails[k]->center.scene_line;
    s[k] = -(l.y() * row + l.z()) / l.x();
  }
  const double q = (s[2] - s[0]) * (s[3] - s[1]) / ((s[1] - s[0]) * (s[3] - s[2]));
  return std::sqrt(q) * gauge;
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
    ASSERT_EQ(truth.rails.size(), 4u);
    const std::array<const RailTruth*, 4> rails{&truth.rails[0], &truth.rails[1], &truth.rails[2], &truth.rails[3]};
    EXPECT_NEAR(cross_ratio_distance(rails, eta(rng), spec.gauge), spec.track_distance, 1e-9 * spec.track_distance);
  }
}

TEST(RailsTruth, EveryAdjacentPairGivesItsDistanceByTheCrossRatio) {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> first(-12.0, -3.0), spacing(2.7, 8.0), alpha(-0.4, 0.2), eta(-0.3, 0.3);
  std::uniform_int_distribution<int> tracks(3, 8);
  for (int i = 0; i < 50; ++i) {
    Camera camera;
    camera.lens = DivisionLens{alpha(rng)};
    RailsSpec spec;
    spec.tracks = {first(rng)};
    const int n = tracks(rng);
    while (static_cast<int>(spec.tracks.size()) < n) spec.tracks.push_back(spec.tracks.back() + spacing(rng));
    RailsView view = i % 2 ? RailsView::pole() : RailsView::cab();
    view.lateral = spec.tracks[static_cast<std::size_t>(i % n)];
    const RailsTruth truth = rails_truth(camera, spec, view);
    ASSERT_EQ(truth.tracks.size(), static_cast<std::size_t>(n));
    ASSERT_EQ(truth.pairs.size(), static_cast<std::size_t>(n - 1));
    EXPECT_EQ(truth.ego_track, i % n);
    for (int p = 0; p < n - 1; ++p) {
      const TrackPairTruth& pair = truth.pairs[static_cast<std::size_t>(p)];
      EXPECT_EQ(pair.left, p);
      EXPECT_EQ(pair.right, p + 1);
      EXPECT_DOUBLE_EQ(pair.distance, spec.tracks[p + 1] - spec.tracks[p]);
      const auto& left = truth.tracks[static_cast<std::size_t>(pair.left)].rails;
      const auto& right = truth.tracks[static_cast<std::size_t>(pair.right)].rails;
      EXPECT_NEAR(cross_ratio_distance({&left[0], &left[1], &right[0], &right[1]}, eta(rng), spec.gauge),
                  pair.distance, 1e-8 * pair.distance)
          << "pair " << p << " of " << n << " tracks";
    }
  }
}

TEST(RailsTruth, TheFourRailsAreTheEgoTrackAndItsNeighbour) {
  Camera camera;
  camera.lens = DivisionLens{-0.2};
  // The default layout: tracks 0 and d, the camera on the first (cab) or beside it (pole).
  const RailsTruth cab = rails_truth(camera, RailsSpec{}, RailsView::cab());
  ASSERT_EQ(cab.tracks.size(), 2u);
  EXPECT_EQ(cab.tracks[1].x, RailsSpec{}.track_distance);
  EXPECT_EQ(cab.ego_track, 0);
  EXPECT_EQ(cab.rails_pair, 0);
  const double expected[] = {-0.75, 0.75, 3.75, 5.25};
  ASSERT_EQ(cab.rails.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(RailsSpec{}.rail_x(k), expected[k]);
    EXPECT_EQ(cab.rails[k].x, expected[k]);
    EXPECT_EQ(cab.rails[k].center.scene_line, cab.tracks[k / 2].rails[k % 2].center.scene_line);
  }
  const RailsTruth pole = rails_truth(camera, RailsSpec{}, RailsView::pole());
  EXPECT_FALSE(pole.ego_track.has_value()) << "the pole stands beside the tracks";
  EXPECT_EQ(pole.rails_pair, 0);

  RailsSpec four;
  four.tracks = {-4.7, 0.0, 4.5, 9.2};
  RailsView view = RailsView::cab();
  auto rails_of = [&](double lateral) {
    view.lateral = lateral;
    return rails_truth(camera, four, view);
  };
  const RailsTruth middle = rails_of(0.0);
  EXPECT_EQ(middle.ego_track, 1);
  EXPECT_EQ(middle.rails_pair, 1);  // the ego track and its right neighbour
  EXPECT_EQ(middle.rails.front().x, -0.75);
  EXPECT_EQ(middle.rails.back().x, 4.5 + 0.75);
  const RailsTruth right = rails_of(9.2);
  EXPECT_EQ(right.ego_track, 3);
  EXPECT_EQ(right.rails_pair, 2);  // its left neighbour at the right end
  EXPECT_EQ(right.rails.front().x, 4.5 - 0.75);
  const RailsTruth between = rails_of(3.2);
  EXPECT_FALSE(between.ego_track.has_value());
  EXPECT_EQ(between.rails_pair, 2);  // the nearest track, 4.5, and 9.2

  RailsSpec one;
  one.tracks = {0.0};
  const RailsTruth lone = rails_truth(camera, one, RailsView::cab());
  EXPECT_TRUE(lone.pairs.empty());
  EXPECT_FALSE(lone.rails_pair.has_value());
  EXPECT_EQ(lone.rails.size(), 2u);
  EXPECT_EQ(lone.ego_track, 0);
}

// Where the brightness of row v crosses halfway from `left` to `right` (grey levels)
// within 3 px of column u; nullopt if it does not.
std::optional<double> step_at(const cv::Mat& image, int v, double u, double left, double right) {
  const double half = 0.5 * (left + right);
  for (int c = static_cast<int>(std::floor(u)) - 3; c <= static_cast<int>(std::ceil(u)) + 2; ++c) {
    if (c < 0 || c + 1 >= image.cols) continue;
    const double a = image.at<std::uint8_t>(v, c), b = image.at<std::uint8_t>(v, c + 1);
    if ((a - half) * (b - half) <= 0.0 && a != b && (a - half) * (left - right) >= 0.0) return c + (a - half) / (a - b);
  }
  return std::nullopt;
}

TEST(RenderRails, DecoysAppearWhereTheTruthSays) {
  const RailsLook look = plain_look();
  Camera camera;
  camera.width = 960;
  camera.height = 540;
  camera.lens = DivisionLens{-0.2};
  RailsSpec spec;
  spec.tracks = {-4.5, 0.0};
  spec.decoys = {{DecoyKind::kerb, 2.4}, {DecoyKind::platform, -6.5}, {DecoyKind::embankment, 3.5}};
  RenderOptions options;
  options.supersampling = 8;
  const RailsRendering r = render_rails(camera, spec, RailsView::cab(), {}, options, look);
  const Camera& cam = r.truth.camera;
  ASSERT_EQ(r.truth.decoys.size(), 3u);
  auto level = [](float radiance) { return 255.0 * radiance; };
  const double ballast = level(look.ballast), grass = level(look.grass);
  // Each edge: a world line along the tracks and the grey levels left and right of it.
  struct Edge {
    const char* what;
    Vec3 point;
    double left, right;
  };
  const DecoyTruth& kerb = r.truth.decoys[0];
  const DecoyTruth& platform = r.truth.decoys[1];
  const DecoyTruth& embankment = r.truth.decoys[2];
  const double w = 0.5 * spec.kerb_width;
  const Edge edges[] = {
      // The camera at x = 0 sees the kerb's left side and its top.
      {"kerb top, left", kerb.point - Vec3(w, 0, 0), level(look.kerb_side), level(look.kerb_top)},
      {"kerb top, right", kerb.point + Vec3(w, 0, 0), level(look.kerb_top), ballast},
      // ... and the platform's right side under its edge strip.
      {"platform edge", platform.point, level(look.platform_edge), level(look.platform_side)},
      {"platform strip", platform.point - Vec3(spec.platform_strip, 0, 0), level(look.platform_top),
       level(look.platform_edge)},
      {"embankment", embankment.point, ballast, grass},
  };
  EXPECT_EQ(kerb.point, Vec3(2.4, 0.0, spec.kerb_height));
  EXPECT_EQ(platform.point, Vec3(-6.5, 0.0, spec.platform_height));
  EXPECT_EQ(embankment.point, Vec3(3.5, 0.0, 0.0));
  for (const Edge& edge : edges) {
    int rows = 0;
    double worst = 0.0;
    for (int v = cam.height / 2; v < cam.height; v += 2) {
      const auto u = column_at_row(cam, edge.point, v), next = column_at_row(cam, edge.point, v + 1);
      // Rows where the edge is steep enough to be a step across the row (a ramp of at most 5 px).
      if (!u || !next || std::abs(*next - *u) > 4.0 || *u < 4 || *u > cam.width - 5) continue;
      const auto found = step_at(r.image, v, *u, edge.left, edge.right);
      ASSERT_TRUE(found.has_value()) << edge.what << " in row " << v << " at column " << *u;
      worst = std::max(worst, std::abs(*found - *u));
      ++rows;
    }
    EXPECT_GT(rows, 20) << edge.what;
    EXPECT_LT(worst, 0.3) << edge.what;
  }
  // The truth's image lines are the edges' images.
  for (const DecoyTruth& d : r.truth.decoys)
    for (const double y : {5.0, 20.0, 80.0}) {
      const auto xi = cam.scene_plane(cam.pose.apply(d.point + y * Vec3::UnitY()));
      ASSERT_TRUE(xi.has_value());
      EXPECT_NEAR(d.edge.scene_line.dot(Vec3(xi->x(), xi->y(), 1.0)), 0.0, 1e-12) << name(d.decoy.kind);
    }
}

// The drive during the shutter moves every ground point seen by a pixel along the track by
// the travel: what is uniform along the track (rails, flat ballast) stays as it is, and a
// shutter open for one sleeper spacing averages every pixel between the rails over one
// period of the sleepers, their duty cycle.
TEST(RenderRails, AShutterOpenForOneSleeperSpacingWashesTheSleepersOutAndLeavesTheRails) {
  Camera camera;
  camera.width = 640;
  camera.height = 368;
  camera.lens = DivisionLens{-0.2};
  const RailsSpec spec;
  RenderOptions options;
  options.supersampling = 4;
  RailsView driving = RailsView::cab();
  driving.shutter_travel = spec.sleeper_spacing;

  // Without sleepers or texture the scene is the same at every point of the drive.
  const RailsLook plain = plain_look();
  const cv::Mat still_plain = render_rails(camera, spec, RailsView::cab(), {}, options, plain).image;
  const cv::Mat driven_plain = render_rails(camera, spec, driving, {}, options, plain).image;
  double most = 0.0;
  cv::minMaxLoc(cv::abs(still_plain - driven_plain), nullptr, &most);
  EXPECT_LE(most, 1.0) << "a scene uniform along the track changed with the drive";

  RailsLook sleepers = plain;
  sleepers.sleeper = 0.30f;
  const RailsRendering still = render_rails(camera, spec, RailsView::cab(), {}, options, sleepers);
  const RailsRendering driven = render_rails(camera, spec, driving, {}, options, sleepers);
  const double duty = spec.sleeper_width / spec.sleeper_spacing;
  const double expected = 255.0 * (sleepers.ballast + duty * (sleepers.sleeper - sleepers.ballast));
  double still_low = 255, still_high = 0, driven_low = 255, driven_high = 0;
  int rows = 0;
  for (int v = 250; v < camera.height; v += 2) {
    // The middle of the camera's track (x = 0) on the ground plane.
    const auto u = column_at_row(still.truth.camera, Vec3(0.0, 0.0, 0.0), v);
    if (!u) continue;
    const int column = static_cast<int>(std::lround(*u));
    const double a = still.image.at<std::uint8_t>(v, column), b = driven.image.at<std::uint8_t>(v, column);
    still_low = std::min(still_low, a);
    still_high = std::max(still_high, a);
    driven_low = std::min(driven_low, b);
    driven_high = std::max(driven_high, b);
    EXPECT_NEAR(b, expected, 2.0) << "row " << v;
    ++rows;
  }
  EXPECT_GT(rows, 40);
  EXPECT_GT(still_high - still_low, 25.0) << "the still frame shows the sleepers";
  EXPECT_LE(driven_high - driven_low, 3.0) << "the driven frame still shows them";
}

TEST(RenderRails, TheCurveMovesTheRailsOnlyBeyondItsStart) {
  const RailsLook look = plain_look();
  Camera camera;
  camera.lens = DivisionLens{-0.15};
  RailsSpec straight;
  RailsSpec curved = straight;
  curved.curve_radius = 150.0;
  curved.curve_start = 12.0;
  RenderOptions options;
  options.supersampling = 4;
  const RailsRendering a = render_rails(camera, straight, RailsView::cab(), {}, options, look);
  const RailsRendering b = render_rails(camera, curved, RailsView::cab(), {}, options, look);
  const Camera& cam = b.truth.camera;
  // Pixels whose ray meets the ground well before the curve see only straight rails.
  const Vec3 eye = cam.center();
  int before = 0, changed_before = 0;
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const auto ray = cam.ray(Vec2(u, v));
      if (!ray) continue;
      const Vec3 d = cam.pose.R.transpose() * *ray;
      if (d.z() >= 0.0 || eye.y() - eye.z() / d.z() * d.y() > curved.curve_start - 2.0) continue;
      ++before;
      changed_before += a.image.at<std::uint8_t>(v, u) != b.image.at<std::uint8_t>(v, u);
    }
  EXPECT_GT(before, cam.width * cam.height / 5);
  EXPECT_EQ(changed_before, 0);
  // Beyond it every rail head is on its arc, not on the straight line's continuation.
  const double top = 255.0 * look.rail_top, bg = 255.0 * look.ballast, mid = 0.5 * (top + bg);
  auto pixel = [&](const cv::Mat& image, const Vec2& p) {
    return image.at<std::uint8_t>(static_cast<int>(std::lround(p.y())), static_cast<int>(std::lround(p.x())));
  };
  int checked = 0;
  for (int k = 0; k < 4; ++k) {
    const double radius = curved.curve_radius - curved.rail_x(k);
    for (const double s : {7.0, 10.0, 13.0}) {
      const double angle = s / curved.curve_radius;  // the arc length s along the track at x = 0
      auto arc = [&](double offset) {
        const double r = radius - offset;
        return cam.project(Vec3(curved.curve_radius - r * std::cos(angle), curved.curve_start + r * std::sin(angle),
                                curved.head_height));
      };
      const auto center = arc(0.0), left = arc(-0.5 * curved.head_width), right = arc(0.5 * curved.head_width);
      const auto line =  // the straight rail's continuation at the same distance
          cam.project(Vec3(curved.rail_x(k), curved.curve_start + radius * std::sin(angle), curved.head_height));
      ASSERT_TRUE(center && left && right && line);
      if (std::abs(right->x() - left->x()) < 2.5 || center->x() < 0 || center->x() > cam.width - 1) continue;
      EXPECT_GT(pixel(b.image, *center), mid) << "rail " << k << ", " << s << " m into the curve";
      EXPECT_LT(pixel(a.image, *center), mid) << "rail " << k << ", " << s << " m into the curve";
      EXPECT_GT(pixel(a.image, *line), mid) << "rail " << k << ", " << s << " m into the curve";
      EXPECT_LT(pixel(b.image, *line), mid) << "rail " << k << ", " << s << " m into the curve";
      ++checked;
    }
  }
  EXPECT_GE(checked, 8);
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
  EXPECT_GT(pole.camera.center().z(), 5.0);
  // Looking down: the optical axis meets the ground.
  EXPECT_LT((pole.camera.pose.R.transpose() * Vec3::UnitZ()).z(), -0.5);
}

TEST(RailsView, RejectsAShutterTravelOutOfRange) {
  for (const double travel : {-0.1, 10.5, std::nan("")}) {
    RailsView view = RailsView::cab();
    view.shutter_travel = travel;
    try {
      view.pose();
      ADD_FAILURE() << "shutter_travel " << travel << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("view shutter_travel"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("must be in [0.000000, 10.000000] metres"), std::string::npos) << e.what();
    }
  }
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

std::string validation_error(const RailsSpec& spec) {
  try {
    spec.validate();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(RailsSpec, RejectsOverlappingTracksMisplacedDecoysAndTightCurves) {
  RailsSpec spec;
  spec.tracks = {-4.7, 0.0, 4.5, 9.2};
  spec.decoys = {{DecoyKind::platform, 11.0}, {DecoyKind::kerb, -6.6}, {DecoyKind::embankment, -8.0}};
  spec.curve_radius = -61.0;  // 50 m beyond the platform
  EXPECT_EQ(validation_error(spec), "(no error)");
  const std::pair<std::function<void(RailsSpec&)>, std::string> cases[] = {
      {[](RailsSpec& s) { s.tracks = {0.0, 2.6}; }, "rails tracks[1] = 2.600000: must be in [2.650000, 100"},
      {[](RailsSpec& s) { s.tracks = {4.5, 0.0}; }, "rails tracks[1] = 0.000000"},
      {[](RailsSpec& s) { s.tracks = {-101.0}; }, "rails tracks[0]"},
      {[](RailsSpec& s) { s.tracks = {0, 3, 6, 9, 12, 15, 18, 21, 24}; }, "9 given, at most 8"},
      {[](RailsSpec& s) { s.decoys = {{DecoyKind::kerb, -5.9}}; }, "decoys[0] (kerb) x = -5.900000: must keep 1.375"},
      {[](RailsSpec& s) { s.decoys = {{DecoyKind::platform, 6.0}}; }, "track at 9.200000 lies beyond it"},
      {[](RailsSpec& s) { s.decoys = {{DecoyKind::embankment, -2.0}}; }, "track at -4.700000 lies beyond it"},
      {[](RailsSpec& s) { s.decoys.push_back({DecoyKind::kerb, 200.0}); }, "decoys[3] (kerb) x = 200"},
      {[](RailsSpec& s) { s.curve_radius = 60.0; }, "|curve_radius| = 60.000000: must be in [61.000000"},
      {[](RailsSpec& s) { s.curve_start = -1.0; }, "curve_start"},
      {[](RailsSpec& s) { s.track_slopes = {0.0, 0.0, 0.0}; }, "track_slopes: 3 given for 4 tracks"},
      {[](RailsSpec& s) { s.track_slopes = {0.0, 0.0, 0.0, 0.0}; }, "track_slopes: for straight tracks without decoys"},
      {[](RailsSpec& s) {
         s.decoys.clear();
         s.curve_radius = 0.0;
         s.track_slopes = {0.0, 0.0, 0.2, 0.2};
       },
       "track_slopes[2] = 0.200000: must be in [-0.100000, 0.100000]"},
      {[](RailsSpec& s) {
         s.decoys.clear();
         s.curve_radius = 0.0;
         s.track_slopes = {0.0, 0.0, -0.04, 0.0};
       },
       "tracks 1 and 2 come closer than their sleepers within 50 m of y = 0"},
  };
  for (const auto& [change, message] : cases) {
    RailsSpec bad = spec;
    change(bad);
    EXPECT_NE(validation_error(bad).find(message), std::string::npos) << validation_error(bad);
  }
}

TEST(RailsSpec, ParsesDecoys) {
  const Decoy kerb = parse_decoy("kerb:2.4");
  EXPECT_EQ(kerb.kind, DecoyKind::kerb);
  EXPECT_EQ(kerb.x, 2.4);
  EXPECT_EQ(kerb.beyond(), 0);
  EXPECT_EQ(parse_decoy("platform:-3").beyond(), -1);
  EXPECT_EQ(parse_decoy("embankment:3").beyond(), 1);
  for (const char* bad : {"wall:2", "kerb", "kerb:", "kerb:2m", "platform:-"})
    EXPECT_THROW(parse_decoy(bad), Error) << bad;
}

}  // namespace
}  // namespace divcam::synth
