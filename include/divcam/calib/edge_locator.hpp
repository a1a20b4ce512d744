// Sub-pixel location of a blurred dark/light edge along a search normal.
#pragma once

#include <optional>
#include <opencv2/core.hpp>

#include "divcam/model/types.hpp"

namespace divcam::calib {

struct EdgeSearch {
  model::Vec2 seed;    // pixels, where the edge is expected
  model::Vec2 normal;  // unit, pointing from the dark to the light side
  // How far (px) the prediction may be off: the edge's peak is searched within +-uncertainty.
  double uncertainty = 1.5;
  // How far (px) from the edge the print stays uniform on each side, i.e. where the
  // neighbouring transitions (of the other polarity) begin: the centroid window never
  // reaches past them.
  double reach_dark = 4.0;
  double reach_light = 4.0;
  // The edge's width (px, the sigma of its derivative) if known, e.g. from the frame's
  // other edges; 0 estimates it from this profile.
  double width = 0.0;
};

struct EdgePoint {
  model::Vec2 position;  // pixels
  double width = 0.0;    // sigma (px) of the edge's derivative (blur, pixel aperture, optics),
                         // corrected for the window's truncation of its tails
  double contrast = 0.0; // grey levels between the light and the dark side
};

// The profile is sampled (bilinear) along the normal every quarter pixel; the edge is the
// centroid of the positive part of its derivative inside a window of +-(3 width + 1/2) px
// about the centroid itself, iterated to a fixed point. A blurred step's derivative is
// symmetric about the edge, so a window centered on the centroid truncates it evenly and
// the centroid is unbiased whatever the blur (a window fixed about the seed would pull the
// estimate towards the seed). The window shrinks, staying centered, to end 2.5 edge widths
// before a neighbouring transition, whose derivative of the other sign would cancel the
// edge's tail on that side. std::nullopt when the window leaves the image, no rising
// peak lies within the uncertainty, the window would be narrower than a pixel, or the step
// is below `min_contrast` grey levels.
std::optional<EdgePoint> locate_edge(const cv::Mat& grey, const EdgeSearch& search,
                                     double min_contrast = 20.0);

}  // namespace divcam::calib
