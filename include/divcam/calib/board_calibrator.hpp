// Calibrating the lens from frames of an AprilTag board:
//
// 1. The tags are detected (TagDetector) only to identify them and seed the sampling.
// 2. Round 0: every detected tag's four edges are sampled between its own corners (a
//    homography per tag), and alpha is fitted to those short lines.
// 3. Rounds 1..n: the image is undistorted with the current lens and the tags detected
//    again (tags lost to strong distortion come back); a homography from all tag
//    corners (board -> undistorted plane) then predicts every board line through the
//    lens (Eq. 6), and each is sampled along its whole length, across the gaps where
//    Kalibr's corner squares continue it; alpha is refitted. The rounds go on while the
//    edge points grow by more than 1 %.
// 4. Edges are located along the predicted arc's normal (edge_locator.hpp) with profiles
//    that reach to the board's neighbouring transitions and a window set by the edge's own
//    blur, estimated per frame as the median edge width of the previous round.
// 5. solve(): one robust joint fit over the lines of all kept frames (lens_fit.hpp),
//    the focal length c from the line homographies (Eq. 2, 5), refusal when the result
//    would not mean anything.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "divcam/board/board.hpp"
#include "divcam/calib/calibration_file.hpp"
#include "divcam/calib/lens_fit.hpp"
#include "divcam/calib/tag_detector.hpp"

namespace divcam::calib {

struct CalibratorOptions {
  bool estimate_center = false;  // the distortion center (2 more parameters)
  bool iterated = false;         // also fit the two-parameter model of Eq. 34
  int max_rounds = 8;            // predict / resample rounds after round 0 (they stop when
                                 // the edge points stop growing)
  int min_lines = 4;
  int min_points_per_line = 12;
  // Refuse when the fit's sigma of alpha exceeds this (the lines are too straight).
  double max_alpha_sigma = 0.005;
  // Frames whose edges are wider than this (px, the median sigma of the edge derivative)
  // are not kept: a board moving during the exposure or far out of focus, where the edge
  // points stop being the print's edges. Focus blur of real cameras is 0.5-2 px.
  double max_edge_width_px = 3.0;
  TagDetectorOptions detector{};
};

struct FrameObservation {
  int index = 0;       // position among the frames offered
  bool kept = false;   // shows the board's lines sharply enough, and adds coverage or a new view
  bool blurred = false;  // its edges are wider than max_edge_width_px
  int new_cells = 0;   // coverage cells it added
  bool new_view = false;  // the board moved by half a tag or more from every kept view
  std::vector<TagDetection> tags;  // all detections, distorted pixels
  int tags_redetected = 0;         // of them, found only in the undistorted image
  std::vector<EdgeLine> lines;     // its sampled board lines
  int rounds = 0;                  // prediction rounds whose lines grew
  double edge_width_px = 0.0;      // median sigma of its edges' derivatives (blur)
  double alpha = 0.0;              // this frame's own estimate ...
  double alpha_sigma = 0.0;        // ... and its sigma (0 without a fit of its own)
};

struct StraightnessStats {
  double rms_px = 0.0;
  double p95_px = 0.0;
};

struct BoardCalibration {
  // calibration.alpha_sigma is the larger of the joint fit's sigma and, with 3 or more
  // kept frames, the standard error of the mean of the frames' own alphas: a lens the
  // model does not quite fit, or edges biased frame by frame, shows there rather than in
  // the points of one frame.
  Calibration calibration;
  double frames_alpha_sigma = 0.0;  // that standard error (0 with fewer than 3 frames)
  LensFit fit;                    // the final fit; fit.lines is parallel to `lines`
  std::vector<EdgeLine> lines;    // every line of every kept frame
  StraightnessStats before;       // straight-line fits to the raw points (alpha = 0)
  StraightnessStats after;        // the fitted arcs
  std::string focal_note;         // why c is 0, when it is
};

class BoardCalibrator {
 public:
  BoardCalibrator(const board::BoardSpec& spec, const CalibratorOptions& options = {});

  // Processes one 8-bit grey frame. Frames that show no board lines, or show them where
  // a kept frame did (no new coverage cell and the board moved by less than half a tag: a
  // still board in a stream), are not kept. Throws divcam::Error for a frame of another size than the first.
  const FrameObservation& add_frame(const cv::Mat& grey);

  const std::vector<FrameObservation>& frames() const { return frames_; }
  double coverage() const;  // fraction of the coverage grid's cells holding edge points

  // The joint fit. Throws divcam::Error, saying why and what to change, when no board was
  // found, the lines are too few, or (with Refusal::when_unsure) alpha's sigma exceeds
  // max_alpha_sigma. Refusal::never still fits, for a report that shows why a calibration
  // was refused.
  enum class Refusal : std::uint8_t { when_unsure, never };
  BoardCalibration solve(Refusal refusal = Refusal::when_unsure) const;

  static constexpr int kCoverageCols = 16;
  static constexpr int kCoverageRows = 9;

 private:
  void mark_coverage(const std::vector<EdgeLine>& lines, std::vector<std::uint8_t>& cells) const;
  bool shows_a_new_view(const FrameObservation& frame) const;

  board::Board board_;
  CalibratorOptions options_;
  TagDetector detector_;
  int width_ = 0;
  int height_ = 0;
  LensParams lens_;  // the running estimate, seeds the next frame
  std::vector<FrameObservation> frames_;
  std::vector<std::uint8_t> covered_;
};

}  // namespace divcam::calib
