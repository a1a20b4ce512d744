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
#include "divcam/rails/ridge_detector.hpp"

namespace divcam::rails {

struct Rail {
  // The undistorted scene-plane line l = (a, b, c), |(a, b)| = 1, and the homogeneous
  // center (n, s) = (a, b, -2 alpha c) of its circle (Eq. 9), both with 3x3 covariances
  // in normalised sensor units (Eq. 1).
  model::Vec3 line;
  model::Mat3 line_covariance;
  model::Vec3 center;
  model::Mat3 center_covariance;
  std::vector<model::Vec2> points_px;  // the ridge points the fit used
  double rms_px = 0.0;                 // their distance to the fitted arc
  double extent_px = 0.0;              // length of the arc they cover
  double width_px = 0.0;               // median width of the rail head
  Polarity polarity = Polarity::bright;  // of the ridge points it was fitted to
  // Neighbouring ridge points share pixels, the blur and the texture, so their residuals
  // are correlated along the rail. The covariances above are those of this many
  // independent points (n / (1 + 2 sum rho_k), see RailFitter::refine), not of all n.
  double effective_points = 0.0;
};

// Of two lines on one rail, which stays: a bright one before a dark one (a dark strip beside
// a polished head is its shadow or its web, not the head the gauge refers to), then the
// one with more points.
bool stronger(const Rail& a, const Rail& b);

struct RailFitOptions {
  double gate_px = 4.0;          // first gathering band around a candidate arc
  double final_gate_px = 2.0;    // the band the gate shrinks to over the iterations
  double max_angle_deg = 15.0;   // ridge normal vs arc normal
  int min_points = 30;
  double min_extent_px = 60.0;
  // Rails are continuous: a ridge point on at least every few pixels of the arc (edgels
  // come about one per pixel of an edge; rain, wear and occlusion thin them). Chance
  // alignments in noise spread a few dozen points over hundreds of pixels.
  double min_points_per_px = 0.15;
  int iterations = 4;
  // How far (pixels) a rail's ridge centers may sit off the head's center line as a
  // whole: under the blur a nearby edge (the head's shaded side, a groove) pulls the
  // gradient maxima. One offset per rail, not averaged down by its points, added to the
  // line's covariance.
  double center_bias_px = 0.05;
};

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
