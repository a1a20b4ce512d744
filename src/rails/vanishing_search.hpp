// Lines through a known vanishing point: the rails of every track in view meet in one
// point of the scene plane (Sec. 4.9), so once it is known (from the strongest lines, or
// from the frames before) a rail is a single angle about it. A one-dimensional histogram
// of the angles at which the ground's ridge points (Eq. 3 undistorted) see it, each point
// counted only where its normal agrees with the arc of that line (Eq. 29), finds rails
// too faint or too short for the two-dimensional Hough over all lines (center_hough.hpp),
// whose peaks the sky's and the buildings' edges compete for.
#pragma once

#include <cmath>
#include <span>
#include <vector>

#include "divcam/model/normalization.hpp"
#include "divcam/model/types.hpp"
#include "ridge_detector.hpp"

namespace divcam::rails {

// Whether a vanishing point (scene plane, homogeneous) lies within ten sensor radii of the
// image center. Beyond, it tells neither up from down nor a row's depth, and the rails'
// angles about it crowd into a few bins.
inline bool near_image(const model::Vec3& vanishing) {
  return std::abs(vanishing.z()) * 10.0 > vanishing.head<2>().norm();
}

struct VanishingSearchOptions {
  double bin_deg = 0.2;        // of the angle about the vanishing point
  double max_angle_deg = 12.0;  // ridge normal vs the arc's normal
  double min_votes = 20.0;
  int max_lines = 32;
};

// Seeds (scene-plane lines through `vanishing`, homogeneous, unit normal) for the
// strongest angles, best first, from the points below the vanishing point. Empty when the
// vanishing point is at infinity or too far from the image for its angles to resolve.
std::vector<model::Vec3> lines_through(const model::Vec3& vanishing, std::span<const RidgePoint> points,
                                       std::span<const model::Vec2> normalized, double alpha,
                                       const VanishingSearchOptions& options = {});

}  // namespace divcam::rails
