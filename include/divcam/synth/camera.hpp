// The synthetic camera (paper, Sec. 3 and Fig. 1): a W x H sensor normalised by Eq. 1, a
// lens, the adjusted focal length c (Sec. 3.2, in half sensor diagonals) and a pose.
//
// Camera frame: x right, y down (image rows), z forward along the optical axis, so that
// a point X projects to the scene plane at xi = c (X/Z, Y/Z) (Eq. 2) and the identity lens
// maps xi to x with the same axes as the pixel grid.
#pragma once

#include <optional>

#include "divcam/model/normalization.hpp"
#include "divcam/model/types.hpp"
#include "divcam/synth/lens.hpp"

namespace divcam::synth {

using model::Mat3;
using model::Vec3;

// A rigid transform that maps points of frame A into frame B: X_B = R X_A + t.
struct Pose {
  Mat3 R = Mat3::Identity();
  Vec3 t = Vec3::Zero();

  Vec3 apply(const Vec3& X) const { return R * X + t; }
  Pose inverse() const { return {R.transpose(), -R.transpose() * t}; }
  // (a * b).apply(X) == a.apply(b.apply(X)).
  Pose operator*(const Pose& other) const { return {R * other.R, R * other.t + t}; }
};

// The world-to-camera pose of a camera at `eye` looking at `target`, its image "up" as
// close to `up` as the view allows. `roll` (radians) then turns the camera clockwise about
// its optical axis as seen from behind it, so the scene appears turned counter-clockwise.
Pose look_at(const Vec3& eye, const Vec3& target, const Vec3& up, double roll = 0.0);

struct Camera {
  int width = 1280;
  int height = 720;
  double c = 1.2;                      // adjusted focal length (Sec. 3.2)
  Lens lens = DivisionLens{};
  Vec2 center_offset_px = Vec2::Zero();  // distortion center minus sensor center (pixels)
  Pose pose;                           // world -> camera

  // Throws divcam::Error naming the bad field (size, c, lens parameters).
  void validate() const;

  model::Normalization normalization() const { return {width, height, center_offset_px}; }
  // Focal length in pixels: c times half the sensor diagonal.
  double focal_px() const { return c * normalization().pixels_per_unit(); }
  // World position of the projection center.
  Vec3 center() const { return pose.inverse().t; }

  // Forward, as the ground truth: world point -> camera frame -> scene plane (Eq. 2) ->
  // distort (the lens, Eq. 6 for the division model) -> pixel (Eq. 1 inverted).
  // nullopt behind the camera or outside the lens's domain; the pixel may lie outside the
  // image.
  std::optional<Vec2> project(const Vec3& world) const;
  // The scene-plane point xi (Eq. 2) of a camera-frame point; nullopt for Z <= 0.
  std::optional<Vec2> scene_plane(const Vec3& camera_point) const;

  // Backward, as the renderer: pixel -> x (Eq. 1) -> xi (lens undistortion, Eq. 3) ->
  // the ray direction (xi, c) in the camera frame. nullopt outside the lens's domain.
  std::optional<Vec3> ray(const Vec2& pixel) const { return ray(pixel, normalization()); }
  // The same with the normalisation computed once (the renderer's inner loop).
  std::optional<Vec3> ray(const Vec2& pixel, const model::Normalization& norm) const;
};

}  // namespace divcam::synth
