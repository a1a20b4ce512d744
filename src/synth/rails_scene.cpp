#include "divcam/synth/rails_scene.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "divcam/core/error.hpp"

namespace divcam::synth {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr std::size_t kMaxTracks = 8, kMaxDecoys = 8;
constexpr double kTrackMargin = 0.05;  // between neighbouring tracks' sleepers
// A track's slope (dx/dy) is at most kMaxSlope (a 1:10 turnout diverges at 0.1), and
// sloped tracks keep their sleepers apart up to kSlopedReachM ahead of y = 0, where a cab
// camera's rails image a few pixels apart.
constexpr double kMaxSlope = 0.1;
constexpr int kSlopedReachM = 50;

void check(const std::string& what, double value, double lo, double hi, const std::string& note = "") {
  if (!(value >= lo && value <= hi))
    throw Error("rails " + what + " = " + std::to_string(value) + ": must be in [" + std::to_string(lo) + ", " +
                std::to_string(hi) + "]" + note);
}

// Value noise for the ballast stones: a hashed lattice, bilinearly interpolated, in [0, 1].
float lattice(std::int64_t i, std::int64_t j) {
  std::uint64_t z = static_cast<std::uint64_t>(i) * 0x9e3779b97f4a7c15ull ^ static_cast<std::uint64_t>(j) * 0xc2b2ae3d27d4eb4full;
  z = (z ^ (z >> 29)) * 0xbf58476d1ce4e5b9ull;
  z ^= z >> 32;
  return static_cast<float>(z & 0xffffff) / static_cast<float>(0xffffff);
}

float value_noise(double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto i = static_cast<std::int64_t>(fx), j = static_cast<std::int64_t>(fy);
  const float tx = static_cast<float>(x - fx), ty = static_cast<float>(y - fy);
  const float a = lattice(i, j) + tx * (lattice(i + 1, j) - lattice(i, j));
  const float b = lattice(i, j + 1) + tx * (lattice(i + 1, j + 1) - lattice(i, j + 1));
  return a + ty * (b - a);
}

// Entry distance of the ray into the slab lo <= o + t d <= hi along one axis: [t0, t1].
bool slab(double o, double d, double lo, double hi, double& t0, double& t1) {
  if (d == 0.0) {
    if (o < lo || o > hi) return false;
    t0 = -kInfinity;
    t1 = kInfinity;
    return true;
  }
  const double a = (lo - o) / d, b = (hi - o) / d;
  t0 = std::min(a, b);
  t1 = std::max(a, b);
  return true;
}

// The same for the vertical cylinder of radius r (possibly infinite) about (cx, cy).
bool cylinder(const Vec3& o, const Vec3& d, double cx, double cy, double r, double& t0, double& t1) {
  const double px = o.x() - cx, py = o.y() - cy;
  const double a = d.x() * d.x() + d.y() * d.y(), b = px * d.x() + py * d.y(), c = px * px + py * py - r * r;
  if (std::isinf(r) || a == 0.0) {
    if (c > 0.0) return false;
    t0 = -kInfinity;
    t1 = kInfinity;
    return true;
  }
  const double discriminant = b * b - a * c;
  if (discriminant < 0.0) return false;
  // The root without cancellation first, the other from their product c / a.
  const double q = -(b + std::copysign(std::sqrt(discriminant), b));
  if (q == 0.0) {
    t0 = t1 = 0.0;
    return true;
  }
  t0 = std::min(q / a, c / q);
  t1 = std::max(q / a, c / q);
  return true;
}

}  // namespace

std::string_view name(DecoyKind kind) {
  switch (kind) {
    case DecoyKind::kerb: return "kerb";
    case DecoyKind::platform: return "platform";
    case DecoyKind::embankment: return "embankment";
  }
  return "?";
}

std::optional<DecoyKind> parse_decoy_kind(std::string_view text) {
  for (const DecoyKind kind : {DecoyKind::kerb, DecoyKind::platform, DecoyKind::embankment})
    if (text == name(kind)) return kind;
  return std::nullopt;
}

int Decoy::beyond() const {
  if (kind == DecoyKind::kerb) return 0;
  return x < 0.0 ? -1 : 1;
}

Decoy parse_decoy(std::string_view text) {
  const auto bad = [&] {
    return Error("decoy '" + std::string(text) + "': expected KIND:X, KIND kerb, platform or embankment, X in metres");
  };
  const auto colon = text.find(':');
  if (colon == std::string_view::npos) throw bad();
  const auto kind = parse_decoy_kind(text.substr(0, colon));
  const std::string_view number = text.substr(colon + 1);
  Decoy decoy;
  const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), decoy.x);
  if (!kind || ec != std::errc() || end != number.data() + number.size()) throw bad();
  decoy.kind = *kind;
  return decoy;
}

void RailsSpec::validate() const {
  check("gauge", gauge, 0.3, 3.0);
  check("head_width", head_width, 0.005, 0.5 * gauge);
  check("head_height", head_height, 0.0, 1.0);
  check("sleeper_length", sleeper_length, gauge + head_width, 10.0);
  check("track_distance", track_distance, sleeper_length + kTrackMargin, 100.0);
  check("sleeper_spacing", sleeper_spacing, 0.1, 10.0);
  check("sleeper_width", sleeper_width, 0.01, sleeper_spacing);
  if (tracks.size() > kMaxTracks)
    throw Error("rails tracks: " + std::to_string(tracks.size()) + " given, at most " + std::to_string(kMaxTracks));
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    const double lo = i == 0 ? -100.0 : tracks[i - 1] + sleeper_length + kTrackMargin;
    check("tracks[" + std::to_string(i) + "]", tracks[i], lo, 100.0, i == 0 ? "" : " (left to right, the sleepers apart)");
  }
  check("kerb_width", kerb_width, 0.01, 1.0);
  check("kerb_height", kerb_height, 0.01, 1.0);
  check("platform_height", platform_height, 0.1, 3.0);
  check("platform_strip", platform_strip, 0.0, 2.0);
  if (decoys.size() > kMaxDecoys)
    throw Error("rails decoys: " + std::to_string(decoys.size()) + " given, at most " + std::to_string(kMaxDecoys));
  const std::vector<double> centers = track_x();
  double farthest = 0.0;  // from x = 0, of the tracks and decoys
  for (const double center : centers) farthest = std::max(farthest, std::abs(center));
  for (std::size_t i = 0; i < decoys.size(); ++i) {
    const Decoy& decoy = decoys[i];
    const std::string what = "decoys[" + std::to_string(i) + "] (" + std::string(name(decoy.kind)) + ") x";
    check(what, decoy.x, -100.0, 100.0);
    farthest = std::max(farthest, std::abs(decoy.x));
    // Beside the sleepers, and no track under a platform or on the grass.
    const double clearance = 0.5 * sleeper_length + (decoy.kind == DecoyKind::kerb ? 0.5 * kerb_width : 0.0);
    for (const double center : centers) {
      if (std::abs(decoy.x - center) < clearance)
        throw Error("rails " + what + " = " + std::to_string(decoy.x) + ": must keep " + std::to_string(clearance) +
                    " m from every track center (one at " + std::to_string(center) + ")");
      if ((center - decoy.x) * decoy.beyond() > 0.0)
        throw Error("rails " + what + " = " + std::to_string(decoy.x) + ": the track at " + std::to_string(center) +
                    " lies beyond it (it covers the side of x away from 0)");
    }
  }
  if (!track_slopes.empty()) {
    if (track_slopes.size() != centers.size())
      throw Error("rails track_slopes: " + std::to_string(track_slopes.size()) + " given for " +
                  std::to_string(centers.size()) + " tracks (one per track)");
    if (curve_radius != 0.0 || !decoys.empty())
      throw Error("rails track_slopes: for straight tracks without decoys (curve_radius 0, no decoys)");
    for (std::size_t i = 0; i < track_slopes.size(); ++i) {
      check("track_slopes[" + std::to_string(i) + "]", track_slopes[i], -kMaxSlope, kMaxSlope);
      // The sleepers apart as far ahead as a camera sees.
      const auto at = [&](std::size_t k) { return centers[k] + track_slopes[k] * kSlopedReachM; };
      if (i > 0 && !(at(i) >= at(i - 1) + sleeper_length + kTrackMargin))
        throw Error("rails track_slopes: tracks " + std::to_string(i - 1) + " and " + std::to_string(i) +
                    " come closer than their sleepers within " + std::to_string(kSlopedReachM) + " m of y = 0");
    }
  }
  if (curve_radius != 0.0)
    check("|curve_radius|", std::abs(curve_radius), farthest + 50.0, 1e5,
          " (or 0: straight), 50 m beyond the farthest track or decoy");
  check("curve_start", curve_start, 0.0, 1e4);
}

std::vector<double> RailsSpec::track_x() const { return tracks.empty() ? std::vector{0.0, track_distance} : tracks; }

double RailsSpec::rail_x(int k) const {
  return track_x().at(static_cast<std::size_t>(k / 2)) + (k % 2 == 0 ? -0.5 : 0.5) * gauge;
}

double RailsSpec::track_slope(int t) const {
  return track_slopes.empty() ? 0.0 : track_slopes.at(static_cast<std::size_t>(t));
}

Vec2 RailsSpec::track_coordinates(double x, double y) const {
  if (curve_radius == 0.0 || y <= curve_start) return {x, y};
  // Polar coordinates about the center of curvature: the radius gives u, the angle s.
  const double sign = curve_radius > 0.0 ? 1.0 : -1.0;
  const double dx = curve_radius - x, dy = y - curve_start;
  return {curve_radius - sign * std::hypot(dx, dy), curve_start + std::abs(curve_radius) * std::atan2(dy, sign * dx)};
}

// The drive during the shutter is sampled every kShutterSampleM at kShutterSampleWidth
// pixels across, finer in proportion on wider images: a ground point 5 m ahead (the nearest
// a cab camera sees) moves about 1 px per sample.
constexpr double kShutterSampleM = 0.025;
constexpr double kShutterSampleWidth = 640.0;

RailsView RailsView::cab() { return {0.0, 0.0, 3.0, 0.04, 0.08, 0.0}; }

RailsView RailsView::pole() { return {-1.5, 0.0, 9.0, 0.25, 0.9, 0.0}; }

Pose RailsView::pose() const {
  check("view pitch", pitch, -1.5, 1.5);
  check("view shutter_travel", shutter_travel, 0.0, 10.0, " metres");
  const Vec3 eye(lateral, along, height);
  const Vec3 forward(std::sin(yaw) * std::cos(pitch), std::cos(yaw) * std::cos(pitch), -std::sin(pitch));
  return look_at(eye, eye + forward, Vec3::UnitZ(), roll);
}

RailsScene::RailsScene(const RailsSpec& spec, const RailsLook& look) : spec_(spec), look_(look) {
  spec_.validate();
  tracks_ = spec_.track_x();
  for (int k = 0; k < 2 * static_cast<int>(tracks_.size()); ++k) rails_.push_back(spec_.rail_x(k));
  for (int t = 0; t < static_cast<int>(tracks_.size()); ++t) slopes_.push_back(spec_.track_slope(t));
}

std::optional<RailsScene::Hit> RailsScene::band(const Vec3& o, const Vec3& d, double u0, double u1, double z0,
                                                double z1, double nearest, double slope) const {
  double z_in, z_out;
  if (!slab(o.z(), d.z(), z0, z1, z_in, z_out)) return std::nullopt;
  // Every hit lies in the ray's stretch [low, high) inside the band's heights, in front of
  // the camera and before `nearest`: the tests below need not run for an empty one (a ray
  // into the sky, or one that a nearer band already stopped).
  const double low = std::max(z_in, 0.0), high = std::min(z_out, nearest);
  if (!(low < high)) return std::nullopt;
  std::optional<Hit> hit;
  // One convex piece of the band, [enter, exit] of the ray across the tracks and along them.
  const auto piece = [&](double enter, double exit) {
    const double t = std::max(enter, z_in);
    if (!(t < std::min(exit, z_out) && t > 0.0 && t < nearest)) return;
    nearest = t;
    hit = Hit{t, z_in > enter};
  };
  const bool curved = spec_.curve_radius != 0.0;
  double x_in, x_out, y_in = -kInfinity, y_out = kInfinity;
  if (slab(o.x() - slope * o.y(), d.x() - slope * d.y(), u0, u1, x_in, x_out) &&
      (!curved || slab(o.y(), d.y(), -kInfinity, spec_.curve_start, y_in, y_out)))
    piece(std::max(x_in, y_in), std::min(x_out, y_out));
  if (!curved) return hit;
  // Beyond the curve's start: the annulus between the radii of u0 and u1 about the center.
  const double sign = spec_.curve_radius > 0.0 ? 1.0 : -1.0;
  const double r0 = sign * (spec_.curve_radius - u0), r1 = sign * (spec_.curve_radius - u1);
  const double inner = std::max(0.0, std::min(r0, r1)), outer = std::max(r0, r1);
  double out_in, out_out, in_in, in_out;
  if (!(outer > 0.0) || !slab(o.y(), d.y(), spec_.curve_start, kInfinity, y_in, y_out) ||
      !(std::max(y_in, low) < std::min(y_out, high)) ||  // that stretch misses the curve's part
      !cylinder(o, d, spec_.curve_radius, spec_.curve_start, outer, out_in, out_out))
    return hit;
  if (inner > 0.0 && cylinder(o, d, spec_.curve_radius, spec_.curve_start, inner, in_in, in_out)) {
    piece(std::max(out_in, y_in), std::min(in_in, y_out));
    piece(std::max(in_out, y_in), std::min(out_out, y_out));
  } else {
    piece(std::max(out_in, y_in), std::min(out_out, y_out));
  }
  return hit;
}

Radiance RailsScene::ground(double x, double y) const {
  const Vec2 track = spec_.track_coordinates(x, y);
  const double u = track.x(), s = track.y();
  for (std::size_t t = 0; t < tracks_.size(); ++t) {
    if (std::abs(u - tracks_[t] - slopes_[t] * s) > 0.5 * spec_.sleeper_length) continue;
    const double phase = s / spec_.sleeper_spacing - std::floor(s / spec_.sleeper_spacing);
    if (phase * spec_.sleeper_spacing < spec_.sleeper_width) return Radiance::all(look_.sleeper);
  }
  const bool grass = std::any_of(spec_.decoys.begin(), spec_.decoys.end(), [&](const Decoy& decoy) {
    return decoy.kind == DecoyKind::embankment && (u - decoy.x) * decoy.beyond() > 0.0;
  });
  float grey = grass ? look_.grass : look_.ballast;
  const float texture = grass ? look_.grass_texture : look_.ballast_texture;
  if (texture > 0.0f && std::abs(x) + std::abs(y) < 1e6) {
    // Two octaves of stones (about 4 and 1.5 cm).
    const float n = 0.65f * value_noise(x / 0.04, y / 0.04) + 0.35f * value_noise(x / 0.015 + 17.0, y / 0.015);
    grey += texture * (n - 0.5f) * 2.0f;
  }
  // Slightly brown ballast or green grass, luma (0.114 B + 0.587 G + 0.299 R) = grey.
  return grass ? Radiance{0.7f * grey, 1.16014f * grey, 0.8f * grey} : Radiance{0.895f * grey, grey, 1.04f * grey};
}

Radiance RailsScene::shade(const Vec3& o, const Vec3& d) const {
  double nearest = kInfinity;
  Radiance colour;
  if (d.z() < 0.0) {
    nearest = -o.z() / d.z();
    colour = ground(o.x() + nearest * d.x(), o.y() + nearest * d.y());
  }
  const auto take = [&](const std::optional<Hit>& hit, float top, float side) {
    if (!hit) return;
    nearest = hit->t;
    colour = Radiance::all(hit->top ? top : side);
  };
  const double half = 0.5 * spec_.head_width;
  for (std::size_t k = 0; k < rails_.size(); ++k) {
    // Its head is head_width wide square to its slope.
    const double slope = slopes_[k / 2], across = half * std::hypot(1.0, slope);
    take(band(o, d, rails_[k] - across, rails_[k] + across, 0.0, spec_.head_height, nearest, slope), look_.rail_top,
         look_.rail_side);
  }
  for (const Decoy& decoy : spec_.decoys) {
    if (decoy.kind == DecoyKind::kerb) {
      const double w = 0.5 * spec_.kerb_width;
      take(band(o, d, decoy.x - w, decoy.x + w, 0.0, spec_.kerb_height, nearest), look_.kerb_top, look_.kerb_side);
    } else if (decoy.kind == DecoyKind::platform) {
      const double u0 = decoy.beyond() > 0 ? decoy.x : -kInfinity, u1 = decoy.beyond() > 0 ? kInfinity : decoy.x;
      const auto hit = band(o, d, u0, u1, 0.0, spec_.platform_height, nearest);
      if (!hit) continue;
      const Vec3 p = o + hit->t * d;
      const bool edge = std::abs(spec_.track_coordinates(p.x(), p.y()).x() - decoy.x) < spec_.platform_strip;
      take(hit, edge ? look_.platform_edge : look_.platform_top, look_.platform_side);
    }
  }
  if (std::isfinite(nearest)) return colour;
  const float elevation = static_cast<float>(std::clamp(d.z() / d.norm(), 0.0, 1.0));
  return look_.sky_horizon + std::sqrt(elevation) * (look_.sky_zenith - look_.sky_horizon);
}

RailsTruth rails_truth(const Camera& camera_in, const RailsSpec& spec, const RailsView& view) {
  spec.validate();
  RailsTruth truth;
  truth.camera = camera_in;
  truth.camera.pose = view.pose();
  truth.camera.validate();
  truth.spec = spec;
  truth.view = view;
  const Vec3 along = Vec3::UnitY();
  const auto line_along = [&](const Vec3& p, const Vec3& direction) {
    return image_line(truth.camera, p, p + direction);
  };
  const auto line = [&](const Vec3& p) { return line_along(p, along); };
  const std::vector<double> centers = spec.track_x();
  const int count = static_cast<int>(centers.size());
  for (int t = 0; t < count; ++t) {
    TrackTruth& track = truth.tracks.emplace_back();
    track.x = centers[t];
    const double slope = spec.track_slope(t), half = 0.5 * spec.head_width * std::hypot(1.0, slope);
    for (int side = 0; side < 2; ++side) {
      RailTruth& rail = track.rails[side];
      rail.x = spec.rail_x(2 * t + side);
      rail.point = Vec3(rail.x, 0.0, spec.head_height);
      rail.direction = Vec3(slope, 1.0, 0.0).normalized();
      rail.center = line_along(rail.point, rail.direction);
      rail.left = line_along(rail.point + Vec3(-half, 0, 0), rail.direction);
      rail.right = line_along(rail.point + Vec3(half, 0, 0), rail.direction);
    }
    if (t > 0) truth.pairs.push_back({t - 1, t, centers[t] - centers[t - 1], slope - spec.track_slope(t - 1)});
  }
  // The ego track is the nearest one when its rails straddle the camera.
  const Vec3 eye = truth.camera.center();
  const double camera_u = spec.track_coordinates(eye.x(), eye.y()).x();
  const auto gap = [&](int t) { return std::abs(centers[t] + spec.track_slope(t) * eye.y() - camera_u); };
  int nearest = 0;
  for (int t = 1; t < count; ++t)
    if (gap(t) < gap(nearest)) nearest = t;
  if (gap(nearest) < 0.5 * spec.gauge) truth.ego_track = nearest;
  if (count > 1) truth.rails_pair = std::min(nearest, count - 2);
  const int first = truth.rails_pair.value_or(0);
  for (int t = first; t < std::min(first + 2, count); ++t)
    truth.rails.insert(truth.rails.end(), truth.tracks[t].rails.begin(), truth.tracks[t].rails.end());
  for (const Decoy& decoy : spec.decoys) {
    DecoyTruth& d = truth.decoys.emplace_back();
    d.decoy = decoy;
    const double height = decoy.kind == DecoyKind::kerb       ? spec.kerb_height
                          : decoy.kind == DecoyKind::platform ? spec.platform_height
                                                              : 0.0;
    d.point = Vec3(decoy.x, 0.0, height);
    d.edge = line(d.point);
  }
  // The rails' vanishing point: the direction +y seen through the lens (Eq. 2, Eq. 6).
  const auto xi = truth.camera.scene_plane(truth.camera.pose.R * along);
  const auto x = xi ? distort(truth.camera.lens, *xi) : std::nullopt;
  if (x) truth.vanishing_point_px = truth.camera.normalization().to_pixel(*x);
  return truth;
}

RailsRendering render_rails(const Camera& camera, const RailsSpec& spec, const RailsView& view, const Effects& effects,
                            const RenderOptions& options, const RailsLook& look) {
  RailsTruth truth = rails_truth(camera, spec, view);
  const RailsScene scene(spec, look);
  effects.validate();
  // One position without a drive (its middle), else at least two.
  const double step = kShutterSampleM * std::min(1.0, kShutterSampleWidth / camera.width);
  const int samples = view.shutter_travel == 0.0 ? 1 : std::max(2, static_cast<int>(std::ceil(view.shutter_travel / step)));
  cv::Mat mean;
  for (int k = 0; k < samples; ++k) {
    RailsView at = view;
    at.along += view.shutter_travel * ((k + 0.5) / samples - 0.5);
    Camera moved = truth.camera;
    moved.pose = at.pose();
    const cv::Mat radiance = render_radiance(scene, moved, options);
    if (mean.empty())
      mean = radiance / samples;
    else
      mean += radiance / samples;
  }
  return {apply_effects(mean, truth.camera, effects), std::move(truth)};
}

}  // namespace divcam::synth
