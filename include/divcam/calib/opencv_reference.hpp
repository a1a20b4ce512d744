// The references divcam's calibration is compared against, their straightness measured
// on the same edge points: cv::calibrateCamera with the radial model restricted to k1
// (k2 = k3 = 0, no tangential terms) on the same frames and tag detections, and a fisheye
// camera calibrated elsewhere (OpenCV's equidistant model, as Kalibr publishes it).
#pragma once

#include <array>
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

// A camera in OpenCV's fisheye model (equidistant, Kannala-Brandt: cv::fisheye), pixels.
struct FisheyeCamera {
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  std::array<double, 4> k{};  // k1..k4
  int width = 0;
  int height = 0;
};

// Reads `camera` (e.g. "cam0") of a Kalibr camchain YAML with camera_model pinhole and
// distortion_model equidistant. Throws divcam::Error naming the file and what is wrong.
FisheyeCamera load_fisheye_camchain(const std::string& path, const std::string& camera = "cam0");

// Straightness in a band of image radius (|x| of Eq. 1): both models' residuals there.
struct StraightnessBand {
  double from = 0.0;
  double to = 0.0;
  int points = 0;
  double division_rms_px = 0.0;   // the fitted lens's arcs (BoardCalibration::fit)
  double reference_rms_px = 0.0;  // the reference camera's straight lines
};

struct ReferenceStraightness {
  StraightnessStats overall;
  std::vector<StraightnessBand> bands;  // center, middle, edge of the image
};

// The kept fit's inlier edge points undistorted by the reference camera
// (cv::fisheye::undistortPoints), one straight line fitted to each board line's points
// (total least squares), and each point's distance to it taken back into the distorted
// image (cv::fisheye::distortPoints of its foot point), so that both models' residuals are
// pixels of the same image. Throws divcam::Error when the camera's size is not the frames'.
ReferenceStraightness fisheye_straightness(const FisheyeCamera& camera, const BoardCalibration& result);

}  // namespace divcam::calib
