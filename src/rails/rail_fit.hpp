// One rail from the ridge points: gather the points along a candidate distorted line and
// refine the line with the constrained arc fit of Eq. 29 (linear in the homogeneous
// center, never a free circle fit), rejecting outliers as the fit tightens. A fitter
// keeps its work buffers, so refining into a reused Rail allocates nothing once the
// buffers have grown to the frame's point counts.
#pragma once

#include <optional>
#include <utility>
#include <span>
#include <vector>

#include "divcam/model/normalization.hpp"
#include "divcam/model/types.hpp"
#include "divcam/rails/types.hpp"
#include "ridge_detector.hpp"

namespace divcam::rails {

// Of two lines on one rail, which stays: a bright one before a dark one (a dark strip beside
// a polished head is its shadow or its web, not the head the gauge refers to), then the
// one with more points.
bool stronger(const Rail& a, const Rail& b);

class RailFitter {
 public:
  RailFitter(const model::Normalization& normalization, double alpha, const RailFitOptions& options = {});

  // Normalised positions of the ridge points (Eq. 1), computed once per frame and passed
  // to refine() along with the points.
  void normalize(std::span<const RidgePoint> points, std::vector<model::Vec2>& out) const;
  std::vector<model::Vec2> normalize(std::span<const RidgePoint> points) const;

  // The rail near the scene-plane line `seed` into `out` (its vectors reused); false, with
  // `out` unspecified, when too few points support it or they cover too short an arc.
  bool refine(const model::Vec3& seed, std::span<const RidgePoint> points, std::span<const model::Vec2> normalized,
              Rail& out);
  std::optional<Rail> refine(const model::Vec3& seed, std::span<const RidgePoint> points,
                             std::span<const model::Vec2> normalized);

  const model::Normalization& normalization() const { return normalization_; }
  double alpha() const { return alpha_; }

 private:
  model::Normalization normalization_;
  double alpha_;
  RailFitOptions options_;
  std::vector<int> nearby_, inliers_;  // work buffers of refine()
  std::vector<model::Vec2> x_;
  std::vector<float> widths_;
  std::vector<std::pair<double, double>> along_;  // (position along the rail, residual)
  std::vector<double> ordered_;                   // the residuals in that order
};

}  // namespace divcam::rails
