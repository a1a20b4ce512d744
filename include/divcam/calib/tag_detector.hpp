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

  model::Vec2 center() const { return 0.25 * (corners[0] + corners[1] + corners[2] + corners[3]); }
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
  // Bits corrected. tag36h11's codes differ in at least 11 bits, so a random quad decodes
  // as one of a board's 36 ids with 2 errors with odds of about 1e-6; blur and JPEG flip
  // single bits of small tags often.
  int max_hamming = 2;
  // Tags whose median side is below this many pixels (or a frame without tags) are also
  // searched in the image upsampled 2x, where apriltag's segmentation resolves 2-px cells.
  double upsample_below_px = 40.0;
  // ... but only while the upsampled region stays below this many pixels (time).
  double max_upsampled_pixels = 4.2e6;
  // The aruco and upsampled passes where apriltag's own left tags out; off where only
  // whether a board is in view matters (the daemon's board watch).
  bool thorough = true;
};

// RAII over apriltag_detector_t with the board's detection family (for Kalibr boards the
// run-time family with the 2-cell border, board::detection_family). Not copyable.
//
// The detector runs apriltag on the image as it is and, for Kalibr boards, on the image
// with white grown by one pixel (a 3x3 maximum): Kalibr's corner squares touch the tags'
// corners, so where the print is sharp the white gaps around a tag are four separate
// regions and apriltag's segmentation never sees the tag's border as one quad; where blur
// has already opened the corners the dilation would erase 2-3 px cells instead. Small tags
// are searched again at twice the resolution, and OpenCV's aruco adds what its own
// segmentation finds (tag36h11 only). The passes are merged by id; a detection
// whose cells, border and surrounding white do not show the board's print of its tag, and
// a tag that disagrees with all of its detected grid neighbours (each tag's own corners
// predict where its neighbours are), are dropped as misdecodes.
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
  // One apriltag pass over a region of the image at `origin` (pixels) magnified `scale`
  // times, its quads found at 1 / `decimate` resolution; the corners are mapped back into
  // the image.
  void detect_pass(const cv::Mat& image, double scale, const model::Vec2& origin, float decimate,
                   std::vector<TagDetection>& found) const;
  // OpenCV's aruco detector (its tag36h11 dictionary): its contour-based segmentation finds
  // tags apriltag misses on strongly curved or rotated views, and the other way round.
  void detect_aruco(const cv::Mat& grey, std::vector<TagDetection>& found) const;
  std::vector<TagDetection> consistent(const cv::Mat& grey, std::vector<TagDetection> found) const;

  board::BoardSpec spec_;
  board::Board board_;
  TagDetectorOptions options_;
  std::shared_ptr<apriltag_family_t> family_;
  apriltag_detector_t* detector_ = nullptr;
};

}  // namespace divcam::calib
