#include "divcam/synth/image_line.hpp"

#include <Eigen/Geometry>

namespace divcam::synth {

ImageLine image_line(const Camera& camera, const Vec3& a, const Vec3& b) {
  ImageLine line;
  // The plane through the projection center and the line, n . X = 0 (camera frame), meets
  // the scene plane Z = c in n_x xi + n_y eta + c n_z = 0 (Eq. 2).
  const Vec3 n = camera.pose.apply(a).cross(camera.pose.apply(b));
  line.scene_line = Vec3(n.x(), n.y(), camera.c * n.z()).normalized();
  const auto* division = std::get_if<DivisionLens>(&camera.lens);
  if (!division || division->alpha == 0.0) return line;
  // Eq. 7: <p, xi> = 1 with p = -(a, b)/d; Eq. 9: m = p / (2 alpha) ~ (a, b, -2 alpha d).
  const double alpha = division->alpha;
  const Vec3& l = line.scene_line;
  line.circle_center = Vec3(l.x(), l.y(), -2.0 * alpha * l.z());
  if (l.z() != 0.0) {
    const Vec2 m = line.circle_center->head<2>() / line.circle_center->z();
    line.circle_radius_squared = m.squaredNorm() - 1.0 / alpha;
  }
  return line;
}

}  // namespace divcam::synth
