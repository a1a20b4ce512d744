#include "divcam/synth/camera.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "divcam/core/error.hpp"

namespace divcam::synth {

Pose look_at(const Vec3& eye, const Vec3& target, const Vec3& up, double roll) {
  const Vec3 z = (target - eye).normalized();
  Vec3 x = z.cross(up);  // camera x (right) for camera y (down) = -up
  if (x.norm() < 1e-9 * up.norm()) throw Error("look_at: the view direction is parallel to 'up'");
  x.normalize();
  const Vec3 y = z.cross(x);
  Mat3 R;  // rows: the camera axes in world coordinates
  R.row(0) = x.transpose();
  R.row(1) = y.transpose();
  R.row(2) = z.transpose();
  // Camera-frame points turn by -roll about z (x right, y down: counter-clockwise on screen).
  const Mat3 roll_rotation = Eigen::AngleAxisd(-roll, Vec3::UnitZ()).toRotationMatrix();
  const Mat3 rotation = roll_rotation * R;
  return {rotation, -rotation * eye};
}

void Camera::validate() const {
  if (width < 2 || height < 2 || width > 16384 || height > 16384)
    throw Error("camera size " + std::to_string(width) + "x" + std::to_string(height) +
                ": width and height must be in [2, 16384]");
  if (!(c > 0.0 && c < 1e6))
    throw Error("camera focal length c = " + std::to_string(c) + ": must be positive (half sensor diagonals)");
  if (!center_offset_px.allFinite() || center_offset_px.cwiseAbs().maxCoeff() > 0.5 * std::max(width, height))
    throw Error("distortion center offset must be finite and inside the image");
  if (!pose.R.allFinite() || !pose.t.allFinite() ||
      !(pose.R.transpose() * pose.R).isApprox(Mat3::Identity(), 1e-9) || pose.R.determinant() < 0)
    throw Error("camera pose: R must be a rotation and t finite");
  synth::validate(lens);
}

std::optional<Vec2> Camera::scene_plane(const Vec3& p) const {
  if (!(p.z() > 0.0)) return std::nullopt;
  return Vec2(c * p.x() / p.z(), c * p.y() / p.z());  // Eq. 2
}

std::optional<Vec2> Camera::project(const Vec3& world) const {
  const auto xi = scene_plane(pose.apply(world));
  if (!xi) return std::nullopt;
  const auto x = distort(lens, *xi);
  if (!x) return std::nullopt;
  return normalization().to_pixel(*x);
}

std::optional<Vec3> Camera::ray(const Vec2& pixel, const model::Normalization& norm) const {
  const auto xi = undistort(lens, norm.to_normalized(pixel));
  if (!xi) return std::nullopt;
  return Vec3(xi->x(), xi->y(), c);
}

}  // namespace divcam::synth
