// The ray-casting renderer: every output pixel is integrated over its square footprint
// (a box filter) with N x N jittered supersamples, each cast through the camera
// (Camera::ray: Eq. 1, the lens's undistortion, the ray (xi, c)) into a Scene. Then the
// image effects of a real camera.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

#include "divcam/synth/camera.hpp"

namespace divcam::synth {

// Linear radiance in [0, 1] per channel (B, G, R).
using Radiance = cv::Vec3f;

class Scene {
 public:
  virtual ~Scene() = default;
  // The radiance seen along the world ray origin + s * direction, s > 0 (direction is not
  // normalised). Called concurrently from several threads.
  virtual Radiance shade(const Vec3& origin, const Vec3& direction) const = 0;
};

struct RenderOptions {
  // N x N samples per pixel, one at a random place in each cell of an N x N grid over the
  // pixel (jittered per pixel, deterministically, so that coverage errors are noise that
  // averages out along an edge rather than a pattern that biases it).
  int supersampling = 4;
  // Supersample only where the scene varies: a pixel whose 16 surrounding pixel-corner
  // samples (its own 4 and its neighbours') agree exactly takes that value. Exact for
  // flat-shaded scenes except features thinner than a pixel that slip between the corner
  // samples; textured regions never agree and are always supersampled.
  bool adaptive = true;
  bool colour = false;  // BGR output; grey (luma) otherwise
};

// A real camera's imperfections, applied in this order to the rendered radiance.
struct Effects {
  double exposure = 1.0;     // gain: grey level = 255 * exposure * radiance (then clipped)
  double vignetting = 0.0;   // relative fall-off at the image corners: gain 1 - v |x|^2 (Eq. 1's x)
  double blur_sigma = 0.0;   // Gaussian blur, pixels
  double noise_sigma = 0.0;  // additive Gaussian noise, grey levels
  int jpeg_quality = 0;      // 0: none, else a JPEG encode/decode at this quality (1..100)
  std::uint64_t seed = 1;    // noise seed

  // Throws divcam::Error naming the field and the allowed range.
  void validate() const;
};

// Radiance image: CV_32FC3 (colour) or CV_32FC1 (luma), pixels without a ray (outside the
// lens's domain) are 0.
cv::Mat render_radiance(const Scene& scene, const Camera& camera, const RenderOptions& options = {});

// 8-bit image (CV_8UC3 or CV_8UC1) from radiance through the effects.
cv::Mat apply_effects(const cv::Mat& radiance, const Camera& camera, const Effects& effects);

// render_radiance then apply_effects.
cv::Mat render(const Scene& scene, const Camera& camera, const Effects& effects = {},
               const RenderOptions& options = {});

}  // namespace divcam::synth
