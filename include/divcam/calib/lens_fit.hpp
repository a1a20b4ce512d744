// Estimating the lens from edge points of straight scene lines (paper, Sec. 4.2, 4.11,
// 4.12).
//
// Each board line L is a straight line <u_L, xi> + e_L = 0 in the undistorted plane,
// |u_L| = 1 (the homogeneous circle center of Eq. 29: m = -u / (2 alpha e), which runs
// off to infinity smoothly as e -> 0, so nearly straight arcs are no special case). With
// the lens x -> x1 = x / (1 + alpha1 x^2) -> xi = x1 / (1 + alpha2 x1^2) (Eq. 34; the
// one-parameter model of Eq. 3 is alpha2 = 0), an edge point x gives
//   f(x) = <u, x1> + e (1 + alpha2 x1^2) = 0,
// and the residual is the geometric distance of the point to the arc, f / |grad_x f|
// (exact to first order in the distance, ~1e-5 px for board arcs), in pixels.
// The fit minimises a Huber loss of these residuals over all lines jointly: one shared
// lens (alpha, optionally alpha2 and the distortion center) and (theta_L, e_L) per line,
// by Levenberg-Marquardt.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "divcam/model/types.hpp"

namespace divcam::calib {

using model::Vec2;

// Edge points of one straight board line in one frame, in pixels of the distorted image.
struct EdgeLine {
  std::vector<Vec2> points;
  int frame = 0;
  int board_line = -1;  // index into board::Board::lines(), for reports
};

struct LensParams {
  double alpha = 0.0;   // Eq. 3 (alpha1 of Eq. 34)
  double alpha2 = 0.0;  // Eq. 34, second step; 0 for the one-parameter model
  Vec2 center_px = Vec2::Zero();  // distortion center offset from the sensor center
};

struct FreeParams {
  bool alpha = true;
  bool alpha2 = false;  // the iterated two-parameter model
  bool center = false;  // 2 more parameters
};

struct LineFit {
  double theta = 0.0;  // u = (cos theta, sin theta)
  double e = 0.0;
  std::vector<double> residuals_px;  // signed, per point
  std::vector<std::uint8_t> inlier;  // 0 for points rejected as outliers
};

struct LensFit {
  LensParams lens;
  double alpha_sigma = 0.0;   // standard deviation of alpha from the fit, each line's points
                              // counted as independent ones by their residuals' correlation
  double alpha2_sigma = 0.0;
  Vec2 center_sigma_px = Vec2::Zero();
  std::vector<LineFit> lines;  // parallel to the input lines
  int points = 0;              // all points
  int inliers = 0;
  double rms_px = 0.0;  // over inliers
  double p95_px = 0.0;  // 95th percentile of |residual| over inliers
  int iterations = 0;
};

// The median of the per-line votes alpha_k = 1 / (m_k^2 - r_k^2) of free circle fits
// (Sec. 4.2), in the coordinates of Eq. 1 about `center_px`. Lines with fewer than 3
// points or whose circle fit is degenerate do not vote; 0 when no line votes.
double vote_alpha(std::span<const EdgeLine> lines, int width, int height,
                  const Vec2& center_px = Vec2::Zero());

// The robust joint fit from `start`, with the parameters in `free` estimated and the
// others held. Lines need at least 3 points. Throws divcam::Error when there are no
// lines or the lines do not determine the free parameters.
LensFit fit_lens(std::span<const EdgeLine> lines, int width, int height, const LensParams& start,
                 const FreeParams& free);

}  // namespace divcam::calib
