// The image of a straight 3D line: its line in the scene plane and, for the division lens,
// the circle it distorts to (paper, Sec. 4.2).
#pragma once

#include <optional>

#include "divcam/synth/camera.hpp"

namespace divcam::synth {

struct ImageLine {
  // (a, b, d), unit norm: a xi + b eta + d = 0 on the scene plane (normalised units).
  Vec3 scene_line = Vec3::Zero();
  // Division lens with alpha != 0 only: the circle center, homogeneous (n, s) ~ (m, 1)
  // with m = p / (2 alpha) (Eq. 9, p from Eq. 7), and r^2 = m^2 - 1/alpha when s != 0
  // (s = 0: the line passes through the distortion center and stays straight).
  std::optional<Vec3> circle_center;
  std::optional<double> circle_radius_squared;
};

// The image of the world line through a and b (neither at the projection center).
ImageLine image_line(const Camera& camera, const Vec3& a, const Vec3& b);

}  // namespace divcam::synth
