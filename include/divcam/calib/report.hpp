// The calibration report picture: on the left the frame with the detected tags, the
// sampled edge points coloured by their residual and the fitted arcs; on the right the
// frame undistorted with the fitted lens and the board lines drawn straight; straightness
// RMS and p95 before and after in the caption; below, every kept view small.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "divcam/calib/board_calibrator.hpp"

namespace divcam::calib {

// A kept frame, small: `thumbnail` is its grey image scaled by kViewScale.
struct ReportView {
  int frame_index = 0;
  cv::Mat thumbnail;
};
inline constexpr double kViewScale = 1.0 / 3.0;  // six views across a report of two frames

// `grey` is the frame `frame_index` of the calibration (8-bit grey). Returns a BGR image
// twice the frame's width plus a caption band, and below it, when there are two or more
// views, every view with its edge points coloured as above, six to a row: the lines of
// every frame, at a glance.
// A non-empty `refusal` (why the calibration was refused) heads the caption in red.
cv::Mat render_report(const cv::Mat& grey, int frame_index, const BoardCalibration& result,
                      const std::vector<FrameObservation>& frames, const std::vector<ReportView>& views = {},
                      const std::string& refusal = {});

}  // namespace divcam::calib
