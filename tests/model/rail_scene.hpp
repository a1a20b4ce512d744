// A real 3D scene for the rail distance (paper, Fig. 7): a ground plane Z = 0 with four
// rails along the world Y axis at X = x0 + {0, g, d, d + g}, seen by a pinhole camera with
// adjusted focal length c (Eq. 2) at a random pose above the ground.
#pragma once

#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "divcam/model/division.hpp"
#include "random_geometry.hpp"

namespace divcam::model::testing {

struct RailScene {
  double gauge = 1.5;
  double distance = 4.5;  // d: rail 1 to rail 3
  double x0 = 0.0;        // world X of rail 1
  double focal = 1.0;     // c of Eq. 2
  Mat3 rotation = Mat3::Identity();  // columns: camera axes in world coordinates
  Vec3 camera = Vec3(0.0, 0.0, 2.0);

  double rail_x(int k) const {
    constexpr std::array<int, 4> gauges{0, 1, 0, 1};
    constexpr std::array<int, 4> distances{0, 0, 1, 1};
    return x0 + gauges[k] * gauge + distances[k] * distance;
  }

  // Eq. 2 in homogeneous form: (xi, 1) ~ (c X, c Y, Z) in camera coordinates.
  Vec3 project(const Vec3& world) const {
    const Vec3 local = rotation.transpose() * (world - camera);
    return {focal * local.x(), focal * local.y(), local.z()};
  }

  // The scene-plane image of rail k: the line through the images of two of its points.
  Vec3 rail_line(int k) const {
    return project({rail_x(k), 0.0, 0.0}).cross(project({rail_x(k), 50.0, 0.0}));
  }

  // Distorted images of points of rail k ahead of the camera, on the 16:9 sensor of
  // normalised width 2 * 0.8716 and height 2 * 0.4903 (Eq. 1).
  std::vector<Vec2> rail_points(int k, const DivisionModel& lens, int samples) const {
    std::vector<Vec2> out;
    for (int i = 0; i < samples; ++i) {
      const Vec3 p = project({rail_x(k), 0.5 + 200.0 * std::pow(i / double(samples), 2.0), 0.0});
      if (!(p.z() > 0.0)) continue;
      const auto x = lens.distort(p.hnormalized());
      if (x && std::abs(x->x()) < 0.8716 && std::abs(x->y()) < 0.4903) out.push_back(*x);
    }
    return out;
  }
};

// A camera 1.5-6 m above the ground looking along the tracks, pitched down 3-35 degrees,
// with random yaw and roll; rails at random lateral offset.
inline RailScene random_rail_scene(RandomGeometry& random) {
  RailScene scene;
  scene.distance = random.uniform(3.4, 6.0);
  scene.x0 = random.uniform(-2.0 * scene.distance, scene.distance);
  scene.focal = random.uniform(0.6, 2.0);
  constexpr double degree = std::numbers::pi / 180.0;
  const double pitch = random.uniform(3.0, 35.0) * degree;
  const double yaw = random.uniform(-25.0, 25.0) * degree;
  const double roll = random.uniform(-10.0, 10.0) * degree;
  const Vec3 forward(std::sin(yaw) * std::cos(pitch), std::cos(yaw) * std::cos(pitch), -std::sin(pitch));
  const Vec3 right = forward.cross(Vec3::UnitZ()).normalized();
  const Vec3 down = forward.cross(right);
  const Vec3 rolled_right = std::cos(roll) * right + std::sin(roll) * down;
  const Vec3 rolled_down = forward.cross(rolled_right);
  scene.rotation.col(0) = rolled_right;
  scene.rotation.col(1) = rolled_down;
  scene.rotation.col(2) = forward;
  scene.camera = Vec3(random.uniform(-1.0, 1.0), random.uniform(-5.0, 0.0), random.uniform(1.5, 6.0));
  return scene;
}

}  // namespace divcam::model::testing
