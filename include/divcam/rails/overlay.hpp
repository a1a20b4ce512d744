// A picture of a measurement on the distorted frame: the fitted arcs of the rails with
// the points they used, the line through the four circle centers (by Sec. 4.9 the centers
// of concurrent scene lines are collinear; when that line passes outside the picture an
// arrow at the border shows its direction), and d +- sigma or why there is none; the rails
// of the other tracks found in light grey, and a line per pair of neighbouring tracks
// (numbered left to right) with its distance or its first flag, the measured pair starred;
// in red the rails that bend away in a frame flagged kCurved, and where each bends to.
#pragma once

#include <opencv2/core.hpp>

#include "divcam/model/normalization.hpp"
#include "divcam/rails/rail_meter.hpp"

namespace divcam::rails {

// `frame` is the measured frame (grey or BGR); the result is BGR.
cv::Mat draw_overlay(const cv::Mat& frame, const Measurement& measurement, const model::Normalization& normalization,
                     double alpha);

}  // namespace divcam::rails
