// An exact double-precision reference for the remap tests, written from the paper's
// formulas and independent of the LUT code (no UndistortMap, no fixed point).
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <vector>

#include <opencv2/core.hpp>

namespace divcam::remap::test {

struct Point {
  double x;
  double y;
};

// Eq. 6, written out: x = xi / (1/2 + sqrt(1/4 - alpha |xi|^2)).
inline std::optional<double> eq6_factor(double alpha, double xi2) {
  const double radicand = 0.25 - alpha * xi2;
  if (radicand < 0) return std::nullopt;
  return 1.0 / (0.5 + std::sqrt(radicand));
}

// Eq. 35 for the iterated model: the stages' Eq. 6 from the last to the first.
inline std::optional<double> eq35_factor(const std::vector<double>& alphas, double xi2) {
  double factor = 1.0;
  for (auto a = alphas.rbegin(); a != alphas.rend(); ++a) {
    const auto f = eq6_factor(*a, xi2 * factor * factor);
    if (!f) return std::nullopt;
    factor *= *f;
  }
  return factor;
}

// The exact source pixel an output pixel (u, v) shows: Eq. 1 of the source size for the
// output pixel (scaled, about the distortion center offset), the distortion factor, and
// Eq. 1 solved for the source pixel.
struct ExactMapping {
  int source_width;
  int source_height;
  int width;  // output
  int height;
  double scale = 1.0;
  Point offset{0, 0};  // of the distortion center from the source center, pixels
  std::function<std::optional<double>(double)> distort_factor;
  // Of the output image's center from the output's middle; the offset if not given.
  std::optional<Point> output_offset = std::nullopt;

  std::optional<Point> operator()(double u, double v) const {
    const double d = std::hypot(double(source_width), double(source_height));
    const Point o = output_offset.value_or(offset);
    const double xi = scale * (2 * (u - o.x) + 1 - width) / d;
    const double eta = scale * (2 * (v - o.y) + 1 - height) / d;
    const auto f = distort_factor(xi * xi + eta * eta);
    if (!f) return std::nullopt;
    return Point{(xi * *f * d - 1 + source_width) / 2 + offset.x,
                 (eta * *f * d - 1 + source_height) / 2 + offset.y};
  }
};

inline bool inside(const Point& p, int width, int height) {
  return p.x >= 0 && p.y >= 0 && p.x <= width - 1 && p.y <= height - 1;
}

// Distance of a point to the border of the pixel-center rectangle (negative outside).
inline double border_distance(const Point& p, int width, int height) {
  return std::min({p.x, p.y, width - 1 - p.x, height - 1 - p.y});
}

// Exact bilinear interpolation of channel `c` of an 8-bit image at a point inside the
// pixel-center rectangle.
inline double bilinear(const cv::Mat& image, int c, Point p) {
  const int x0 = std::min(static_cast<int>(std::floor(p.x)), image.cols - 2);
  const int y0 = std::min(static_cast<int>(std::floor(p.y)), image.rows - 2);
  const double fx = p.x - x0, fy = p.y - y0;
  const int n = image.channels();
  const auto at = [&](int y, int x) { return double(image.ptr<std::uint8_t>(y)[x * n + c]); };
  return (at(y0, x0) * (1 - fx) + at(y0, x0 + 1) * fx) * (1 - fy) +
         (at(y0 + 1, x0) * (1 - fx) + at(y0 + 1, x0 + 1) * fx) * fy;
}

inline double nearest(const cv::Mat& image, int c, Point p) {
  return image.ptr<std::uint8_t>(static_cast<int>(std::lround(p.y)))[std::lround(p.x) * image.channels() + c];
}

// Counts of a comparison against the exact reference rounded to 8 bits (the ideal
// output): pixels compared, pixels more than 1 level off, the largest difference.
struct ErrorStats {
  long compared = 0;
  long over_one = 0;
  double max_error = 0;
  void add(double ours, double exact) {
    const double e = std::abs(ours - std::round(exact));
    ++compared;
    if (e > 1) ++over_one;
    max_error = std::max(max_error, e);
  }
  double over_one_fraction() const { return compared ? double(over_one) / compared : 0.0; }
};

// Images: uniform noise (the worst case for interpolation) and a rendered scene (smooth
// shading, sharp anti-aliased edges of a rotated checkerboard).
inline cv::Mat random_image(int width, int height, int channels, std::uint32_t seed) {
  cv::Mat image(height, width, CV_8UC(channels));
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> level(0, 255);
  for (int y = 0; y < height; ++y) {
    auto* p = image.ptr<std::uint8_t>(y);
    for (int i = 0; i < width * channels; ++i) p[i] = static_cast<std::uint8_t>(level(rng));
  }
  return image;
}

inline cv::Mat rendered_image(int width, int height, int channels, std::uint32_t seed) {
  cv::Mat image(height, width, CV_8UC(channels));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(0, 3.14159), cell(6, 20);
  const double a = angle(rng), size = cell(rng);
  for (int y = 0; y < height; ++y) {
    auto* p = image.ptr<std::uint8_t>(y);
    for (int x = 0; x < width; ++x) {
      const double s = (x * std::cos(a) + y * std::sin(a)) / size;
      const double t = (-x * std::sin(a) + y * std::cos(a)) / size;
      // A smoothstep-edged checkerboard: edges about one pixel wide.
      const auto edge = [&](double w) { return std::clamp(0.5 + size * std::sin(3.14159 * w) / 3, 0.0, 1.0); };
      const double board = edge(s) * edge(t) + (1 - edge(s)) * (1 - edge(t));
      for (int c = 0; c < channels; ++c)
        p[x * channels + c] =
            static_cast<std::uint8_t>(std::lround(30 + 190 * board + 20 * std::sin(0.05 * x + c)));
    }
  }
  return image;
}

}  // namespace divcam::remap::test
