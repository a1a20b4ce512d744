#include "divcam/synth/rails_scene.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "divcam/core/error.hpp"

namespace divcam::synth {
namespace {

void check(const char* what, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi))
    throw Error(std::string("rails ") + what + " = " + std::to_string(value) + ": must be in [" + std::to_string(lo) +
                ", " + std::to_string(hi) + "]");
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
    t0 = -std::numeric_limits<double>::infinity();
    t1 = std::numeric_limits<double>::infinity();
    return true;
  }
  const double a = (lo - o) / d, b = (hi - o) / d;
  t0 = std::min(a, b);
  t1 = std::max(a, b);
  return true;
}

}  // namespace

void RailsSpec::validate() const {
  check("gauge", gauge, 0.3, 3.0);
  check("head_width", head_width, 0.005, 0.5 * gauge);
  check("head_height", head_height, 0.0, 1.0);
  check("sleeper_length", sleeper_length, gauge + head_width, 10.0);
  check("track_distance", track_distance, sleeper_length + 0.05, 100.0);
  check("sleeper_spacing", sleeper_spacing, 0.1, 10.0);
  check("sleeper_width", sleeper_width, 0.01, sleeper_spacing);
}

double RailsSpec::rail_x(int k) const {
  const double track = k < 2 ? 0.0 : track_distance;
  return track + (k % 2 == 0 ? -0.5 : 0.5) * gauge;
}

RailsView RailsView::cab() { return {0.0, 0.0, 3.0, 0.04, 0.08, 0.0}; }

RailsView RailsView::pole() { return {-1.5, 0.0, 9.0, 0.25, 0.9, 0.0}; }

Pose RailsView::pose() const {
  check("view pitch", pitch, -1.5, 1.5);
  const Vec3 eye(lateral, along, height);
  const Vec3 forward(std::sin(yaw) * std::cos(pitch), std::cos(yaw) * std::cos(pitch), -std::sin(pitch));
  return look_at(eye, eye + forward, Vec3::UnitZ(), roll);
}

RailsScene::RailsScene(const RailsSpec& spec, const RailsLook& look) : spec_(spec), look_(look) { spec_.validate(); }

Radiance RailsScene::ground(double x, double y) const {
  for (double centre : {0.0, spec_.track_distance}) {
    if (std::abs(x - centre) > 0.5 * spec_.sleeper_length) continue;
    const double phase = y / spec_.sleeper_spacing - std::floor(y / spec_.sleeper_spacing);
    if (phase * spec_.sleeper_spacing < spec_.sleeper_width) return Radiance::all(look_.sleeper);
  }
  float grey = look_.ballast;
  if (look_.ballast_texture > 0.0f && std::abs(x) + std::abs(y) < 1e6) {
    // Two octaves of stones (about 4 and 1.5 cm).
    const float n = 0.65f * value_noise(x / 0.04, y / 0.04) + 0.35f * value_noise(x / 0.015 + 17.0, y / 0.015);
    grey += look_.ballast_texture * (n - 0.5f) * 2.0f;
  }
  return {0.895f * grey, grey, 1.04f * grey};  // slightly brown, luma (0.114 B + 0.587 G + 0.299 R) = grey
}

Radiance RailsScene::shade(const Vec3& o, const Vec3& d) const {
  double nearest = std::numeric_limits<double>::infinity();
  Radiance colour;
  if (d.z() < 0.0) {
    nearest = -o.z() / d.z();
    colour = ground(o.x() + nearest * d.x(), o.y() + nearest * d.y());
  }
  const double half = 0.5 * spec_.head_width;
  for (int k = 0; k < 4; ++k) {
    // The rail as a box, infinite along y: the slabs in x and z.
    const double x = spec_.rail_x(k);
    double x0, x1, z0, z1;
    if (!slab(o.x(), d.x(), x - half, x + half, x0, x1) || !slab(o.z(), d.z(), 0.0, spec_.head_height, z0, z1))
      continue;
    const double enter = std::max(x0, z0), exit = std::min(x1, z1);
    if (!(enter < exit && enter > 0.0 && enter < nearest)) continue;
    nearest = enter;
    colour = Radiance::all(z0 > x0 ? look_.rail_top : look_.rail_side);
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
  const double half = 0.5 * spec.head_width;
  const Vec3 along = Vec3::UnitY();
  for (int k = 0; k < 4; ++k) {
    RailTruth& rail = truth.rails[k];
    rail.x = spec.rail_x(k);
    rail.point = Vec3(rail.x, 0.0, spec.head_height);
    rail.direction = along;
    auto edge = [&](double offset) {
      const Vec3 p = rail.point + Vec3(offset, 0, 0);
      return image_line(truth.camera, p, p + along);
    };
    rail.centre = edge(0.0);
    rail.left = edge(-half);
    rail.right = edge(half);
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
  return {render(scene, truth.camera, effects, options), std::move(truth)};
}

}  // namespace divcam::synth
