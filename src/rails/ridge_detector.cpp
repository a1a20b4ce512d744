#include "ridge_detector.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "divcam/core/error.hpp"

namespace divcam::rails {
namespace {

float bilinear(const cv::Mat& image, double u, double v) {
  const int u0 = static_cast<int>(std::floor(u));
  const int v0 = static_cast<int>(std::floor(v));
  const float fu = static_cast<float>(u - u0), fv = static_cast<float>(v - v0);
  const float* r0 = image.ptr<float>(v0) + u0;
  const float* r1 = image.ptr<float>(v0 + 1) + u0;
  return (1 - fv) * ((1 - fu) * r0[0] + fu * r0[1]) + fv * ((1 - fu) * r1[0] + fu * r1[1]);
}

// OpenCV's default border, BORDER_REFLECT_101: ... 2 1 | 0 1 2 ... n-1 | n-2 ...
int reflect(int i, int n) {
  while (i < 0 || i >= n) i = i < 0 ? -i : 2 * (n - 1) - i;
  return i;
}

}  // namespace

RidgeDetector::RidgeDetector(const RidgeOptions& options) : options_(options) {
  if (!(options.blur_sigma_px >= 0.0) || !(options.blur_sigma_px <= 20.0) || !(options.max_width_px >= 1.0) ||
      !(options.max_width_px <= 1000.0) || !(options.min_gradient > 0.0f) ||
      !(options.min_opposition > 0.0 && options.min_opposition <= 1.0))
    throw Error("ridge options out of range: blur_sigma_px in [0, 20], max_width_px in [1, 1000], "
                "min_gradient > 0 and min_opposition in (0, 1] are required");
  // The Gaussian of cv::GaussianBlur for float images: 2 round(4 sigma) + 1 taps.
  const int radius = options.blur_sigma_px > 0.0 ? (cvRound(options.blur_sigma_px * 8.0 + 1.0) | 1) / 2 : 0;
  std::vector<double> taps(static_cast<std::size_t>(radius) + 1, 1.0);
  double sum = 1.0;
  for (int k = 1; k <= radius; ++k) {
    taps[k] = std::exp(-0.5 * k * k / (options.blur_sigma_px * options.blur_sigma_px));
    sum += 2.0 * taps[k];
  }
  for (const double tap : taps) kernel_.push_back(static_cast<float>(tap / sum));
}

void RidgeDetector::detect(const cv::Mat& grey, const cv::Mat& mask, std::vector<RidgePoint>& out,
                           float gradient_ratio) {
  if (!(gradient_ratio > 0.0f)) throw Error("rail detection needs a gradient ratio above 0");
  if (grey.type() != CV_8UC1)
    throw Error("rail detection needs an 8-bit single-channel image, got OpenCV type " +
                std::to_string(grey.type()));
  if (grey.cols < 8 || grey.rows < 8)
    throw Error("rail detection needs an image of at least 8x8 pixels, got " +
                std::to_string(grey.cols) + "x" + std::to_string(grey.rows));
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != grey.size()))
    throw Error("rail detection mask must be CV_8UC1 of the image's size");
  // The rows to filter: those of the mask and, around them, the reach of the walk across
  // a strip (pair_edgels) and of the sub-pixel interpolation.
  first_row_ = 0;
  end_row_ = grey.rows;
  if (!mask.empty()) {
    int first = grey.rows, last = -1;
    for (int v = 0; v < mask.rows; ++v) {
      const unsigned char* row = mask.ptr<unsigned char>(v);
      if (std::find_if(row, row + mask.cols, [](unsigned char m) { return m != 0; }) != row + mask.cols) {
        first = std::min(first, v);
        last = v;
      }
    }
    const int reach = static_cast<int>(std::ceil(options_.max_width_px)) + 4;
    first_row_ = last < 0 ? 0 : std::max(0, first - reach);
    end_row_ = last < 0 ? 0 : std::min(grey.rows, last + 1 + reach);
  }
  filter(grey);
  find_edgels(mask, gradient_ratio * options_.min_gradient);
  out.clear();
  if (options_.polarity != Polarity::dark) pair_edgels(Polarity::bright, out);
  if (options_.polarity != Polarity::bright) pair_edgels(Polarity::dark, out);
}

// Gaussian smoothing and Sobel gradients scaled by 1/8 (cv::GaussianBlur and cv::Sobel
// with ksize 3, scale 0.125, BORDER_REFLECT_101) of the rows [first_row_, end_row_).
void RidgeDetector::filter(const cv::Mat& grey) {
  const int cols = grey.cols, rows = grey.rows;
  const int radius = static_cast<int>(kernel_.size()) - 1;
  blurred_rows_.create(rows, cols, CV_32F);
  smoothed_.create(rows, cols, CV_32F);
  gx_.create(rows, cols, CV_32F);
  gy_.create(rows, cols, CV_32F);
  magnitude_.create(rows, cols, CV_32F);
  if (end_row_ <= first_row_) return;
  line_.resize(static_cast<std::size_t>(cols + 2 * radius));
  column_sum_.resize(static_cast<std::size_t>(cols));
  column_difference_.resize(static_cast<std::size_t>(cols));
  // The gradients need the smoothed rows one beyond, those the blurred rows `radius` beyond.
  const int smooth_first = std::max(0, first_row_ - 1), smooth_end = std::min(rows, end_row_ + 1);
  const int blur_first = std::max(0, smooth_first - radius), blur_end = std::min(rows, smooth_end + radius);
  const float* k = kernel_.data();
  for (int v = blur_first; v < blur_end; ++v) {
    const unsigned char* in = grey.ptr<unsigned char>(v);
    for (int u = -radius; u < cols + radius; ++u) line_[static_cast<std::size_t>(u + radius)] = in[reflect(u, cols)];
    const float* l = line_.data() + radius;
    float* out = blurred_rows_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) out[u] = k[0] * l[u];
    for (int j = 1; j <= radius; ++j)
      for (int u = 0; u < cols; ++u) out[u] += k[j] * (l[u - j] + l[u + j]);
  }
  for (int v = smooth_first; v < smooth_end; ++v) {
    const float* center = blurred_rows_.ptr<float>(v);
    float* out = smoothed_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) out[u] = k[0] * center[u];
    for (int j = 1; j <= radius; ++j) {
      const float* above = blurred_rows_.ptr<float>(reflect(v - j, rows));
      const float* below = blurred_rows_.ptr<float>(reflect(v + j, rows));
      for (int u = 0; u < cols; ++u) out[u] += k[j] * (above[u] + below[u]);
    }
  }
  float* sum = column_sum_.data();
  float* difference = column_difference_.data();
  for (int v = first_row_; v < end_row_; ++v) {
    const float* above = smoothed_.ptr<float>(reflect(v - 1, rows));
    const float* center = smoothed_.ptr<float>(v);
    const float* below = smoothed_.ptr<float>(reflect(v + 1, rows));
    for (int u = 0; u < cols; ++u) {
      sum[u] = above[u] + 2.0f * center[u] + below[u];
      difference[u] = below[u] - above[u];
    }
    float* gx = gx_.ptr<float>(v);
    float* gy = gy_.ptr<float>(v);
    float* m = magnitude_.ptr<float>(v);
    for (int u = 1; u < cols - 1; ++u) {
      gx[u] = 0.125f * (sum[u + 1] - sum[u - 1]);
      gy[u] = 0.125f * (difference[u - 1] + 2.0f * difference[u] + difference[u + 1]);
    }
    gx[0] = gx[cols - 1] = 0.0f;  // the reflected neighbours are equal
    gy[0] = 0.125f * (2.0f * difference[1] + 2.0f * difference[0]);
    gy[cols - 1] = 0.125f * (2.0f * difference[cols - 2] + 2.0f * difference[cols - 1]);
    for (int u = 0; u < cols; ++u) m[u] = std::sqrt(gx[u] * gx[u] + gy[u] * gy[u]);
  }
}

// Canny-style non-maximum suppression along the gradient, with the sub-pixel position
// of the maximum from a parabola through three samples of the gradient magnitude.
void RidgeDetector::find_edgels(const cv::Mat& mask, float min_gradient) {
  edgels_.clear();
  edgel_index_.create(magnitude_.size(), CV_32S);
  for (int v = first_row_; v < end_row_; ++v) std::fill_n(edgel_index_.ptr<int>(v), edgel_index_.cols, -1);
  const int border = 3;
  for (int v = std::max(border, first_row_); v < std::min(magnitude_.rows - border, end_row_); ++v) {
    const float* m = magnitude_.ptr<float>(v);
    const float* gx = gx_.ptr<float>(v);
    const float* gy = gy_.ptr<float>(v);
    const unsigned char* keep = mask.empty() ? nullptr : mask.ptr<unsigned char>(v);
    int* index = edgel_index_.ptr<int>(v);
    for (int u = border; u < magnitude_.cols - border; ++u) {
      if (m[u] < min_gradient || (keep && !keep[u])) continue;
      const double du = gx[u] / m[u], dv = gy[u] / m[u];
      const float ahead = bilinear(magnitude_, u + du, v + dv);
      const float behind = bilinear(magnitude_, u - du, v - dv);
      if (!(m[u] >= ahead && m[u] > behind)) continue;
      const double curvature = behind - 2.0 * m[u] + ahead;
      const double t = curvature < 0.0 ? std::clamp(0.5 * (behind - ahead) / curvature, -0.5, 0.5) : 0.0;
      index[u] = static_cast<int>(edgels_.size());
      edgels_.push_back({{u + t * du, v + t * dv}, {du, dv}, m[u]});
    }
  }
}

// Walks from each edgel across the strip (along its gradient for a bright strip,
// against it for a dark one) and pairs it with the first edgel that faces it. An edgel
// of the same orientation on the way ends the walk: that is a step, not a strip.
void RidgeDetector::pair_edgels(Polarity polarity, std::vector<RidgePoint>& out) {
  paired_.assign(edgels_.size(), 0);
  const double sign = polarity == Polarity::bright ? 1.0 : -1.0;
  const double step = 0.5;
  for (std::size_t i = 0; i < edgels_.size(); ++i) {
    if (paired_[i]) continue;
    const Edgel& a = edgels_[i];
    const model::Vec2 direction = sign * a.gradient;
    const float at_edge = sign * smoothed_.at<float>(cvRound(a.pixel.y()), cvRound(a.pixel.x()));
    for (double t = 1.0; t <= options_.max_width_px; t += step) {
      const model::Vec2 p = a.pixel + t * direction;
      const int u = static_cast<int>(std::lround(p.x())), v = static_cast<int>(std::lround(p.y()));
      if (u < 0 || v < first_row_ || u >= edgel_index_.cols || v >= end_row_) break;
      // Inside a strip the image stays brighter (darker) than at its edge; once it is
      // not, the walk has left the strip without meeting the other edge.
      if (sign * smoothed_.at<float>(v, u) < at_edge) break;
      const int j = edgel_index_.at<int>(v, u);
      if (j < 0 || static_cast<std::size_t>(j) == i) continue;
      const Edgel& b = edgels_[static_cast<std::size_t>(j)];
      const double facing = a.gradient.dot(b.gradient);
      if (facing > 0.0) break;
      if (-facing < options_.min_opposition || paired_[static_cast<std::size_t>(j)]) continue;
      model::Vec2 normal = a.gradient - b.gradient;
      normal.normalize();
      const double width = std::abs((b.pixel - a.pixel).dot(normal));
      out.push_back({0.5 * (a.pixel + b.pixel), normal, static_cast<float>(width),
                     std::min(a.magnitude, b.magnitude), polarity});
      paired_[i] = paired_[static_cast<std::size_t>(j)] = 1;
      break;
    }
  }
}

}  // namespace divcam::rails
