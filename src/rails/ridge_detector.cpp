#include "divcam/rails/ridge_detector.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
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

}  // namespace

RidgeDetector::RidgeDetector(const RidgeOptions& options) : options_(options) {
  if (!(options.blur_sigma_px >= 0.0) || !(options.max_width_px >= 1.0) ||
      !(options.min_gradient > 0.0f) || !(options.min_opposition > 0.0 && options.min_opposition <= 1.0))
    throw Error("ridge options out of range: blur_sigma_px >= 0, max_width_px >= 1, "
                "min_gradient > 0 and min_opposition in (0, 1] are required");
}

void RidgeDetector::detect(const cv::Mat& grey, const cv::Mat& mask, std::vector<RidgePoint>& out) {
  if (grey.type() != CV_8UC1)
    throw Error("rail detection needs an 8-bit single-channel image, got OpenCV type " +
                std::to_string(grey.type()));
  if (grey.cols < 8 || grey.rows < 8)
    throw Error("rail detection needs an image of at least 8x8 pixels, got " +
                std::to_string(grey.cols) + "x" + std::to_string(grey.rows));
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != grey.size()))
    throw Error("rail detection mask must be CV_8UC1 of the image's size");
  grey.convertTo(smoothed_, CV_32F);
  if (options_.blur_sigma_px > 0.0)
    cv::GaussianBlur(smoothed_, smoothed_, cv::Size(), options_.blur_sigma_px);
  cv::Sobel(smoothed_, gx_, CV_32F, 1, 0, 3, 0.125);
  cv::Sobel(smoothed_, gy_, CV_32F, 0, 1, 3, 0.125);
  cv::magnitude(gx_, gy_, magnitude_);
  find_edgels(mask);
  pair_edgels(out);
}

// Canny-style non-maximum suppression along the gradient, with the sub-pixel position
// of the maximum from a parabola through three samples of the gradient magnitude.
void RidgeDetector::find_edgels(const cv::Mat& mask) {
  edgels_.clear();
  edgel_index_.create(magnitude_.size(), CV_32S);
  edgel_index_.setTo(-1);
  const int border = 3;
  for (int v = border; v < magnitude_.rows - border; ++v) {
    const float* m = magnitude_.ptr<float>(v);
    const float* gx = gx_.ptr<float>(v);
    const float* gy = gy_.ptr<float>(v);
    const unsigned char* keep = mask.empty() ? nullptr : mask.ptr<unsigned char>(v);
    int* index = edgel_index_.ptr<int>(v);
    for (int u = border; u < magnitude_.cols - border; ++u) {
      if (m[u] < options_.min_gradient || (keep && !keep[u])) continue;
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
void RidgeDetector::pair_edgels(std::vector<RidgePoint>& out) {
  out.clear();
  paired_.assign(edgels_.size(), 0);
  const double sign = options_.polarity == Polarity::bright ? 1.0 : -1.0;
  const double step = 0.5;
  for (std::size_t i = 0; i < edgels_.size(); ++i) {
    if (paired_[i]) continue;
    const Edgel& a = edgels_[i];
    const model::Vec2 direction = sign * a.gradient;
    const float at_edge = sign * smoothed_.at<float>(cvRound(a.pixel.y()), cvRound(a.pixel.x()));
    for (double t = 1.0; t <= options_.max_width_px; t += step) {
      const model::Vec2 p = a.pixel + t * direction;
      const int u = static_cast<int>(std::lround(p.x())), v = static_cast<int>(std::lround(p.y()));
      if (u < 0 || v < 0 || u >= edgel_index_.cols || v >= edgel_index_.rows) break;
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
                     std::min(a.magnitude, b.magnitude)});
      paired_[i] = paired_[static_cast<std::size_t>(j)] = 1;
      break;
    }
  }
}

}  // namespace divcam::rails
