// The reference divcam's calibration is compared against: cv::calibrateCamera with the
// radial model restricted to k1 (k2 = k3 = 0, no tangential terms), on the same frames
// and the same tag detections, its straightness measured on the same edge points.
#pragma once

#include <optional>
#include <string>

#include "divcam/calib/board_calibrator.hpp"

namespace divcam::calib {

struct OpenCvK1Result {
  double k1 = 0.0;
  double focal_px = 0.0;
  double reprojection_rms_px = 0.0;  // cv::calibrateCamera's own figure
  int views = 0;
  // The edge points undistorted with OpenCV's model (cv::undistortPoints), fitted with
  // straight lines: residuals in pixels of the undistorted image.
  StraightnessStats straightness;
};

// Needs at least `min_views` kept frames with tags (OpenCV cannot calibrate from one
// view of a plane); std::nullopt otherwise.
std::optional<OpenCvK1Result> calibrate_opencv_k1(const board::Board& board,
                                                  const std::vector<FrameObservation>& frames,
                                                  const std::vector<EdgeLine>& lines, int width,
                                                  int height, int min_views = 3);

}  // namespace divcam::calib
