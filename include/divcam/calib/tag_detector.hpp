// Finding the board's tags with the apriltag library. The detections only identify tags
// and seed the edge sampling: AprilTag fits straight lines to curved edges, so its
// corners are biased under distortion (DESIGN, numerical notes).
#pragma once

#include <apriltag/apriltag.h>

#include <array>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "divcam/board/board.hpp"
#include "divcam/model/types.hpp"

namespace divcam::calib {

struct TagDetection {
  int id = 0;
  // Image positions (pixels) of the tag's corner square, in board::Tag's order:
  // bottom-left, bottom-right, top-right, top-left of the upright tag.
  std::array<model::Vec2, 4> corners;
  int hamming = 0;         // bits corrected
  double margin = 0.0;     // apriltag's decision margin
};

struct TagDetectorOptions {
  // One by default: apriltag's worker pool races between its threads (upstream
  // AprilRobotics/apriltag#387, #184); a clean-clone ASan run crashed in a worker once.
  int threads = 1;
  // Full resolution for the quads: decimation loses the small tags near the corners of
  // strongly distorted images, where the lines bend most.
  float quad_decimate = 1.0f;
  float quad_sigma = 0.0f;
  // Curved tag edges fit straight lines worse than apriltag's default (10) allows.
  float max_line_fit_mse = 30.0f;
  int max_hamming = 1;
};

// RAII over apriltag_detector_t with the board's detection family (for Kalibr boards the
// run-time family with the 2-cell border, board::detection_family). Not copyable.
class TagDetector {
 public:
  explicit TagDetector(const board::BoardSpec& spec, const TagDetectorOptions& options = {});
  ~TagDetector();
  TagDetector(const TagDetector&) = delete;
  TagDetector& operator=(const TagDetector&) = delete;

  // The board's tags in an 8-bit grey image (ids outside the board are dropped; of two
  // detections of one id the one with the larger margin is kept), sorted by id.
  // Throws divcam::Error for an image that is not CV_8UC1.
  std::vector<TagDetection> detect(const cv::Mat& grey) const;

 private:
  board::BoardSpec spec_;
  int max_hamming_;
  std::shared_ptr<apriltag_family_t> family_;
  apriltag_detector_t* detector_ = nullptr;
};

}  // namespace divcam::calib
