// The calibration report picture: on the left the frame with the detected tags, the
// sampled edge points coloured by their residual and the fitted arcs; on the right the
// frame undistorted with the fitted lens and the board lines drawn straight; straightness
// RMS and p95 before and after in the caption.
#pragma once

#include <opencv2/core.hpp>

#include "divcam/calib/board_calibrator.hpp"

namespace divcam::calib {

// `grey` is the frame `frame_index` of the calibration (8-bit grey). Returns a BGR image
// twice the frame's width plus a caption band.
cv::Mat render_report(const cv::Mat& grey, int frame_index, const BoardCalibration& result,
                      const std::vector<FrameObservation>& frames);

}  // namespace divcam::calib
