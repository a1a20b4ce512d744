// The distance of two parallel railway tracks from one distorted image (paper, Sec. 4.10,
// Eq. 26-28): d = sqrt(q) g with q = (m1, m4; m3, m2) the cross-ratio of the centers of
// the four rail circles, g the known gauge.
//
// Rails 1, 2 are the first track, 3, 4 the second, numbered in order across both tracks
// and measured at the same feature (e.g. all rail-head center lines, then g = 1.5 m).
// d is then the distance between corresponding rails (1 to 3, 2 to 4), in the unit of g.
//
// The centers are homogeneous, (m, 1) ~ (n, s), as circle_center_of_line() and
// fit_arc() return them, so rails through the image center (s -> 0) are no special case.
// Because (n, s) = diag(1, 1, -2 alpha) l, the cross-ratio of the centers equals that of
// the undistorted scene lines l (Eq. 23), so the lines may be passed instead. For
// alpha == 0 the centers (n, 0) are the lines projected onto the line at infinity, which
// keeps the cross-ratio unless the rails' images are parallel (a camera looking straight
// down): the lines always work.
//
// Measured centers are never exactly collinear (their rails never exactly concurrent).
// Without covariances the cross-ratio projects them orthogonally onto the line that fits
// their unit vectors best (cross_ratio.hpp). With a 3x3 covariance per homogeneous center
// (in the same scale as the center, e.g. ArcFit::center_covariance; its part along the
// center, a change of scale, is dropped) the common line is the one the centers most
// likely lie on, to first order (the least sum of (m_k . o)^2 / (o^T Sigma_k o)), and each
// center moves onto it along its covariance: a rail seen only over a short piece turns
// about that piece to meet the well-known rails, instead of moving them. sigma is then the
// first-order standard deviation of that d, the four centers independent, by central
// differences along each covariance's principal axes (sigma_d = g sigma_q / (2 sqrt(q))).
#pragma once

#include <array>

#include "divcam/model/types.hpp"

namespace divcam::model {

struct RailDistance {
  enum class Status {
    ok,
    degenerate,      // a center zero or not finite, two centers coincide, or all equal
    non_positive_q,  // q <= 0: rails not in the order 1, 2, 3, 4 across the tracks, or too noisy
  };
  Status status = Status::degenerate;
  double q = 0.0;         // (m1, m4; m3, m2), Eq. 27 (when not degenerate)
  double distance = 0.0;  // d, Eq. 28; meaningful only when ok()
  double sigma = 0.0;     // first-order standard deviation of d; 0 without covariances
  // How far the centers miss a common line (CrossRatio::collinearity). Centers of images
  // of parallel rails are collinear (their lines meet in the vanishing point); a large
  // value means the rails are not parallel or a fit is wrong.
  double collinearity = 0.0;

  bool ok() const { return status == Status::ok; }
};

// A short English description of the status, for error messages.
const char* to_string(RailDistance::Status status);

// Eq. 28 from four homogeneous centers (or scene lines), without uncertainty.
// Throws divcam::Error unless gauge is finite and > 0.
RailDistance rail_distance(const std::array<Vec3, 4>& centers, double gauge);

// How the measured centers are made collinear (above).
enum class Collinear {
  orthogonal,   // moved orthogonally onto the line that fits their unit vectors best
  most_likely,  // moved along their covariances onto the line they most likely lie on
};

// Eq. 28 with first-order sigma, the centers made collinear as `collinear` says. The most
// likely line lets a poorly known rail give way to the others; it also makes four lines
// that are no rails agree, so what decides which lines are rails tests them orthogonally.
// Where a covariance leaves the most likely line undetermined (zero across the line), the
// orthogonal projection is used. Throws divcam::Error unless gauge is finite and > 0 and
// every covariance is finite.
RailDistance rail_distance(const std::array<Vec3, 4>& centers, const std::array<Mat3, 4>& covariances, double gauge,
                           Collinear collinear = Collinear::most_likely);

}  // namespace divcam::model
