// Rendered cab scenes for the rails tests: the camera, and two renders of one scene joined
// across the tracks (tracks beyond a lateral position that look different: rusty heads, no
// sleepers).
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

#include "divcam/synth/rails_scene.hpp"

namespace divcam::rails {

// What a real camera adds to a render: Gaussian blur, noise and a JPEG round trip.
inline synth::Effects camera_effects(double blur_sigma, double noise_sigma, int jpeg_quality, std::uint64_t seed = 1) {
  synth::Effects e;
  e.blur_sigma = blur_sigma;
  e.noise_sigma = noise_sigma;
  e.jpeg_quality = jpeg_quality;
  e.seed = seed;
  return e;
}

// A camera of `width` x `height` pixels with the division lens `alpha` (Eq. 3).
inline synth::Camera cab_camera(int width, int height, double alpha) {
  synth::Camera c;
  c.width = width;
  c.height = height;
  c.lens = synth::DivisionLens{alpha};
  return c;
}

// `near` where the pixel's ray meets the plane of the rail heads at x <= split, `far`
// beyond: two renders of one camera, view and noise seed that differ only beyond the
// split (the ballast, its texture and the noise are the same in both), so the join is
// one scene whose tracks beyond the split look like `far`'s.
inline cv::Mat join(const cv::Mat& near, const cv::Mat& far, const synth::RailsTruth& truth, double split) {
  const synth::Camera& cam = truth.camera;
  const model::Vec3 eye = cam.center();
  const model::Normalization normalization = cam.normalization();
  cv::Mat out = near.clone();
  for (int v = 0; v < out.rows; ++v)
    for (int u = 0; u < out.cols; ++u) {
      const auto ray = cam.ray(model::Vec2(u, v), normalization);
      if (!ray) continue;
      const model::Vec3 d = cam.pose.R.transpose() * *ray;
      if (!(d.z() < 0.0)) continue;
      const double t = (truth.spec.head_height - eye.z()) / d.z();
      if (eye.x() + t * d.x() > split) out.at<unsigned char>(v, u) = far.at<unsigned char>(v, u);
    }
  return out;
}

}  // namespace divcam::rails
