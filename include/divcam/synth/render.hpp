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

// The grey renders' radiance (BT.601 weights).
inline float luma(const Radiance& r) { return 0.114f * r[0] + 0.587f * r[1] + 0.299f * r[2]; }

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

// A real camera's imperfections, applied in this order to the rendered radiance. Levels
// are 8-bit grey levels at every bit depth, so a scene looks the same at every depth.
struct Effects {
  double exposure = 1.0;     // gain: grey level = 255 * exposure * radiance (then clipped)
  // Uneven light: a gain ramping linearly across the image, from 1 at the brightest image
  // corner down to 1 / light_ramp at the opposite one (it only darkens, so it clips
  // nothing that exposure did not).
  double light_ramp = 1.0;
  double light_ramp_angle = 0.0;  // direction of growing light, radians from +x (right) towards +y (down)
  double vignetting = 0.0;   // relative fall-off at the image corners: gain 1 - v |x|^2 (Eq. 1's x)
  // Linear motion blur: the image averaged along a straight path of this length (pixels,
  // 0: none) centered on each pixel.
  double motion_blur_length = 0.0;
  double motion_blur_angle = 0.0;  // the path's direction, radians from +x towards +y
  double blur_sigma = 0.0;   // Gaussian blur, pixels
  double noise_sigma = 0.0;  // additive Gaussian noise, grey levels
  // Quantisation: 8 (CV_8U), 12 (CV_16U holding 12-bit samples times 16, as machine-vision
  // cameras and TUM-VI's PNGs store them) or 16 (CV_16U, full range).
  int bit_depth = 8;
  int jpeg_quality = 0;      // 0: none, else a JPEG encode/decode at this quality (1..100; 8-bit only)
  std::uint64_t seed = 1;    // noise seed

  // Throws divcam::Error naming the field and the allowed range.
  void validate() const;
  // The stored value of grey level 255 (255, 65520 or 65535) and the step between stored
  // values (16 for 12-bit samples, else 1).
  int full_scale() const { return sample_step() * ((1 << bit_depth) - 1); }
  int sample_step() const { return bit_depth == 12 ? 16 : 1; }
};

// The light ramp's gain at pixel (u, v) of a width x height image is
// plane[0] + plane[1] u + plane[2] v.
cv::Vec3d light_gain_plane(const Effects& effects, int width, int height);

// Radiance image: CV_32FC3 (colour) or CV_32FC1 (luma), pixels without a ray (outside the
// lens's domain) are 0.
cv::Mat render_radiance(const Scene& scene, const Camera& camera, const RenderOptions& options = {});

// The image (CV_8UC3 or CV_8UC1, CV_16U for bit depths above 8) from radiance through the
// effects.
cv::Mat apply_effects(const cv::Mat& radiance, const Camera& camera, const Effects& effects);

// render_radiance then apply_effects.
cv::Mat render(const Scene& scene, const Camera& camera, const Effects& effects = {},
               const RenderOptions& options = {});

}  // namespace divcam::synth
