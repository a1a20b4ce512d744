#include "divcam/synth/render.hpp"

#include <cmath>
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

}  // namespace

void Effects::validate() const {
  check_range("exposure", exposure, 1e-3, 100.0);
  check_range("vignetting", vignetting, 0.0, 1.0);
  check_range("blur_sigma", blur_sigma, 0.0, 50.0);
  check_range("noise_sigma", noise_sigma, 0.0, 255.0);
  check_range("jpeg_quality", jpeg_quality, 0, 100);
}

cv::Mat render_radiance(const Scene& scene, const Camera& camera, const RenderOptions& options) {
  camera.validate();
  const int n = options.supersampling;
  if (n < 1 || n > 16) throw Error("supersampling " + std::to_string(n) + ": must be in [1, 16]");
  const model::Normalization norm = camera.normalization();
  const Mat3 to_world = camera.pose.R.transpose();
  const Vec3 origin = camera.centre();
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
          image.at<float>(v, u) = 0.114f * value[0] + 0.587f * value[1] + 0.299f * value[2];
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
  if (effects.vignetting > 0.0) {
    const model::Normalization norm = camera.normalization();
    cv::Mat gain(signal.size(), CV_32FC1);
    for (int v = 0; v < gain.rows; ++v)
      for (int u = 0; u < gain.cols; ++u)
        gain.at<float>(v, u) =
            static_cast<float>(1.0 - effects.vignetting * norm.to_normalized(Vec2(u, v)).squaredNorm());
    if (signal.channels() == 3) cv::cvtColor(gain, gain, cv::COLOR_GRAY2BGR);
    cv::multiply(signal, gain, signal);
  }
  if (effects.blur_sigma > 0.0) cv::GaussianBlur(signal, signal, cv::Size(), effects.blur_sigma);
  if (effects.noise_sigma > 0.0) {
    cv::Mat noise(signal.size(), signal.type());
    cv::RNG rng(effects.seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, effects.noise_sigma);
    signal += noise;
  }
  cv::Mat image;
  signal.convertTo(image, signal.channels() == 3 ? CV_8UC3 : CV_8UC1);  // rounds and clips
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
