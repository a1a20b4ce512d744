#include "divcam/synth/render.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "divcam/core/error.hpp"

namespace divcam::synth {
namespace {

// A deterministic hash of (pixel, sample) to two uniform numbers in [0, 1) (splitmix64).
inline std::pair<double, double> jitter(int u, int v, int k) {
  std::uint64_t z = (static_cast<std::uint64_t>(static_cast<std::uint32_t>(u)) << 40) ^
                    (static_cast<std::uint64_t>(static_cast<std::uint32_t>(v)) << 16) ^
                    static_cast<std::uint64_t>(k);
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  constexpr double kScale = 1.0 / 4294967296.0;
  return {static_cast<double>(z >> 32) * kScale, static_cast<double>(z & 0xffffffffull) * kScale};
}

void check_range(const char* what, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi))
    throw Error(std::string("effect ") + what + " = " + std::to_string(value) + ": must be in [" +
                std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

// The path sampled every 1/8 pixel, each sample split over its four nearest taps
// (bilinear), normalised to sum 1. Odd-sized with the path's center on the center tap,
// so the blur does not shift the image.
cv::Mat motion_blur_kernel(double length, double angle) {
  const int half = static_cast<int>(std::ceil(0.5 * length)) + 1;
  cv::Mat kernel = cv::Mat::zeros(2 * half + 1, 2 * half + 1, CV_32FC1);
  const int samples = std::max(2, static_cast<int>(std::ceil(8.0 * length)));
  for (int i = 0; i < samples; ++i) {
    const double t = ((i + 0.5) / samples - 0.5) * length;
    const double x = half + t * std::cos(angle), y = half + t * std::sin(angle);
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const auto fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
    kernel.at<float>(y0, x0) += (1 - fx) * (1 - fy);
    kernel.at<float>(y0, x0 + 1) += fx * (1 - fy);
    kernel.at<float>(y0 + 1, x0) += (1 - fx) * fy;
    kernel.at<float>(y0 + 1, x0 + 1) += fx * fy;
  }
  return kernel / cv::sum(kernel)[0];
}

}  // namespace

void Effects::validate() const {
  constexpr double kTurn = 2.0 * std::numbers::pi;
  check_range("exposure", exposure, 1e-3, 100.0);
  check_range("light_ramp", light_ramp, 1.0, 100.0);
  check_range("light_ramp_angle (radians)", light_ramp_angle, -kTurn, kTurn);
  check_range("vignetting", vignetting, 0.0, 1.0);
  check_range("motion_blur_length", motion_blur_length, 0.0, 200.0);
  check_range("motion_blur_angle (radians)", motion_blur_angle, -kTurn, kTurn);
  check_range("blur_sigma", blur_sigma, 0.0, 50.0);
  check_range("noise_sigma", noise_sigma, 0.0, 255.0);
  if (bit_depth != 8 && bit_depth != 12 && bit_depth != 16)
    throw Error("effect bit_depth = " + std::to_string(bit_depth) + ": must be 8, 12 or 16");
  check_range("jpeg_quality", jpeg_quality, 0, 100);
  if (jpeg_quality > 0 && bit_depth != 8)
    throw Error("effect jpeg_quality = " + std::to_string(jpeg_quality) +
                " needs bit_depth 8 (JPEG holds 8-bit samples)");
}

cv::Vec3d light_gain_plane(const Effects& effects, int width, int height) {
  const double du = std::cos(effects.light_ramp_angle), dv = std::sin(effects.light_ramp_angle);
  // Position along the ramp's direction of the image's corner pixels: the darkest and
  // the brightest.
  double lo = 0.0, hi = 0.0;
  for (const double s : {(width - 1) * du, (height - 1) * dv, (width - 1) * du + (height - 1) * dv}) {
    lo = std::min(lo, s);
    hi = std::max(hi, s);
  }
  if (!(hi > lo)) return {1.0, 0.0, 0.0};
  const double darkest = 1.0 / effects.light_ramp;
  const double slope = (1.0 - darkest) / (hi - lo);
  return {darkest - slope * lo, slope * du, slope * dv};
}

cv::Mat render_radiance(const Scene& scene, const Camera& camera, const RenderOptions& options) {
  camera.validate();
  const int n = options.supersampling;
  if (n < 1 || n > 16) throw Error("supersampling " + std::to_string(n) + ": must be in [1, 16]");
  const model::Normalization norm = camera.normalization();
  const Mat3 to_world = camera.pose.R.transpose();
  const Vec3 origin = camera.center();
  auto sample = [&](const Vec2& pixel) {
    const auto ray = camera.ray(pixel, norm);
    return ray ? scene.shade(origin, to_world * *ray) : Radiance(0, 0, 0);
  };
  const int width = camera.width, height = camera.height;

  // Pixel-corner samples: corner (i, j) sits at pixel position (i - 1/2, j - 1/2).
  cv::Mat corners;
  if (options.adaptive) {
    corners.create(height + 1, width + 1, CV_32FC3);
    cv::parallel_for_(cv::Range(0, height + 1), [&](const cv::Range& rows) {
      for (int j = rows.start; j < rows.end; ++j)
        for (int i = 0; i <= width; ++i) corners.at<Radiance>(j, i) = sample(Vec2(i - 0.5, j - 0.5));
    });
  }
  auto uniform = [&](int u, int v, Radiance* value) {
    const Radiance first = corners.at<Radiance>(v, u);
    for (int j = std::max(v - 1, 0); j <= std::min(v + 2, height); ++j)
      for (int i = std::max(u - 1, 0); i <= std::min(u + 2, width); ++i)
        if (corners.at<Radiance>(j, i) != first) return false;
    *value = first;
    return true;
  };

  const float weight = 1.0f / static_cast<float>(n * n);
  cv::Mat image(height, width, options.colour ? CV_32FC3 : CV_32FC1);
  cv::parallel_for_(cv::Range(0, height), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      for (int u = 0; u < width; ++u) {
        Radiance value;
        if (!options.adaptive || !uniform(u, v, &value)) {
          value = Radiance(0, 0, 0);
          for (int k = 0; k < n * n; ++k) {
            const auto [ju, jv] = jitter(u, v, k);
            value += sample(Vec2(u - 0.5 + (k % n + ju) / n, v - 0.5 + (k / n + jv) / n));
          }
          value *= weight;
        }
        if (options.colour) {
          image.at<Radiance>(v, u) = value;
        } else {
          image.at<float>(v, u) = luma(value);
        }
      }
    }
  });
  return image;
}

cv::Mat apply_effects(const cv::Mat& radiance, const Camera& camera, const Effects& effects) {
  effects.validate();
  cv::Mat signal;
  radiance.convertTo(signal, radiance.type(), 255.0 * effects.exposure);
  if (effects.light_ramp > 1.0 || effects.vignetting > 0.0) {
    const cv::Vec3d light = light_gain_plane(effects, signal.cols, signal.rows);
    const model::Normalization norm = camera.normalization();
    cv::Mat gain(signal.size(), CV_32FC1);
    for (int v = 0; v < gain.rows; ++v)
      for (int u = 0; u < gain.cols; ++u)
        gain.at<float>(v, u) =
            static_cast<float>((light[0] + light[1] * u + light[2] * v) *
                               (1.0 - effects.vignetting * norm.to_normalized(Vec2(u, v)).squaredNorm()));
    if (signal.channels() == 3) cv::cvtColor(gain, gain, cv::COLOR_GRAY2BGR);
    cv::multiply(signal, gain, signal);
  }
  if (effects.motion_blur_length > 0.0)
    cv::filter2D(signal, signal, -1, motion_blur_kernel(effects.motion_blur_length, effects.motion_blur_angle));
  if (effects.blur_sigma > 0.0) cv::GaussianBlur(signal, signal, cv::Size(), effects.blur_sigma);
  if (effects.noise_sigma > 0.0) {
    cv::Mat noise(signal.size(), signal.type());
    cv::RNG rng(effects.seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, effects.noise_sigma);
    signal += noise;
  }
  // Quantised at the bit depth (convertTo rounds and clips); 12-bit samples are then
  // clipped to 12 bits and moved to the top of their 16.
  const int levels = (1 << effects.bit_depth) - 1;
  cv::Mat image;
  signal.convertTo(image, CV_MAKETYPE(effects.bit_depth == 8 ? CV_8U : CV_16U, signal.channels()), levels / 255.0);
  if (effects.sample_step() > 1) {
    cv::min(image, cv::Scalar::all(levels), image);
    image *= effects.sample_step();
  }
  if (effects.jpeg_quality > 0) {
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, effects.jpeg_quality});
    image = cv::imdecode(jpeg, cv::IMREAD_UNCHANGED);
  }
  return image;
}

cv::Mat render(const Scene& scene, const Camera& camera, const Effects& effects, const RenderOptions& options) {
  effects.validate();
  return apply_effects(render_radiance(scene, camera, options), camera, effects);
}

}  // namespace divcam::synth
