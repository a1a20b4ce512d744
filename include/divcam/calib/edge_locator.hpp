// Sub-pixel location of a straight-ish dark/light edge along a search normal.
#pragma once

#include <optional>
#include <opencv2/core.hpp>

#include "divcam/model/types.hpp"

namespace divcam::calib {

struct EdgeSearch {
  model::Vec2 seed;    // pixels, where the edge is expected
  model::Vec2 normal;  // unit, pointing from the dark to the light side
  double half_width = 3.0;  // search from seed - half_width * normal to seed + half_width * normal
};

// Samples the grey image (bilinear) along the normal every quarter pixel and returns the
// centroid of the intensity derivative around its strongest dark-to-light peak. For an
// area-sampled step edge the centroid of the derivative of the linearly interpolated
// profile is exactly the edge position (no pixel locking), and a symmetric blur keeps
// it. std::nullopt when the search leaves the image, the peak's support touches the end
// of the search (another edge, or the edge lies outside), or the step between the ends
// is below `min_contrast` grey levels.
std::optional<model::Vec2> locate_edge(const cv::Mat& grey, const EdgeSearch& search,
                                       double min_contrast = 20.0);

}  // namespace divcam::calib
