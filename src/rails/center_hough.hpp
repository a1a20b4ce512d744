// The Hough transform of distorted lines, done in the distorted frame.
//
// With alpha known, an edgel x with normal w lies on exactly one distorted line: the
// circle whose center Eq. 32 gives. In homogeneous form, with <w, x> allowed to vanish
// (a line through the distortion center, center at infinity),
//
//   (n, s) = (2 alpha <w,x> x + (1 - alpha x^2) w,  2 alpha <w,x>),   m = n / s,
//
// and the circle is the image of the scene-plane line <n/|n|, xi> = rho with
// rho = <w, x> / |n| (Eq. 10 with p = 2 alpha m). The accumulator is this chart of the
// center space: theta = angle of n, rho. It stays bounded where the centers run off to
// infinity, and has no singularity at alpha = 0. Each edgel votes along the centers of
// the arcs through x (Eq. 29) whose direction is within a small window of w.
#pragma once

#include <span>
#include <vector>

#include "divcam/model/normalization.hpp"
#include "divcam/model/types.hpp"
#include "divcam/rails/types.hpp"
#include "ridge_detector.hpp"

namespace divcam::rails {

struct HoughPeak {
  model::Vec3 line;  // (cos theta, sin theta, -rho): <line, (xi, 1)> = 0
  double votes = 0.0;
};

class CenterHough {
 public:
  CenterHough(const model::Normalization& normalization, double alpha, const HoughOptions& options = {});

  // The strongest local maxima, best first. `points` are in pixels.
  std::vector<HoughPeak> peaks(std::span<const RidgePoint> points);

 private:
  model::Normalization normalization_;
  double alpha_;
  HoughOptions options_;
  double rho_max_;
  double rho_bin_;
  int rho_bins_;
  std::vector<float> accumulator_, smoothed_;
};

}  // namespace divcam::rails
