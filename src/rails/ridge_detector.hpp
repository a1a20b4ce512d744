// Rail heads as ridges: a rail head is a bright (or, for grooved tram rails seen from
// some angles, dark) strip a few pixels wide. Its two edges have opposite gradients, so
// an edgel is kept only when another edgel facing it is found across the strip; their
// midpoint lies on the head's center line (the feature the 1.5 m gauge refers to,
// paper Sec. 4.10) and the two gradients give its normal.
//
// The smoothing and the gradients are written out (OpenCV's filters build their engines
// on the heap per call) and run only over the rows a mask touches, so a tracked frame
// costs neither allocation nor work away from the rails.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "divcam/model/types.hpp"
#include "divcam/rails/types.hpp"

namespace divcam::rails {

struct RidgePoint {
  model::Vec2 pixel;   // the center of the strip, sub-pixel, (u, v) = (column, row)
  model::Vec2 normal;  // unit normal across the strip (orientation arbitrary)
  float width_px = 0;  // distance between the two edges
  float strength = 0;  // the weaker of the two edge gradients
  Polarity polarity = Polarity::bright;  // of this strip: bright or dark
};

class RidgeDetector {
 public:
  explicit RidgeDetector(const RidgeOptions& options = {});

  // Ridge points of an 8-bit grey image; with a non-empty `mask` (CV_8UC1, same size)
  // only edges where mask != 0 are used. Each edge's gradient must reach
  // gradient_ratio x options().min_gradient (a search that already knows where the rails
  // run asks less). Throws divcam::Error for other image types and a ratio not above 0.
  void detect(const cv::Mat& grey, const cv::Mat& mask, std::vector<RidgePoint>& out, float gradient_ratio = 1.0f);

  const RidgeOptions& options() const { return options_; }
  // The last image smoothed and its gradients (CV_32F, grey levels and grey levels per
  // pixel), valid in the rows [first_row(), end_row()): those within reach of the mask.
  const cv::Mat& smoothed() const { return smoothed_; }
  const cv::Mat& gradient_x() const { return gx_; }
  const cv::Mat& gradient_y() const { return gy_; }
  int first_row() const { return first_row_; }
  int end_row() const { return end_row_; }

 private:
  struct Edgel {
    model::Vec2 pixel;
    model::Vec2 gradient;  // unit, towards the brighter side
    float magnitude;
  };
  void filter(const cv::Mat& grey);
  void find_edgels(const cv::Mat& mask, float min_gradient);
  void pair_edgels(Polarity polarity, std::vector<RidgePoint>& out);

  RidgeOptions options_;
  std::vector<float> kernel_;  // the Gaussian's taps 0..radius
  std::vector<float> line_, column_sum_, column_difference_;  // one row each
  int first_row_ = 0, end_row_ = 0;  // the rows filtered for this image
  cv::Mat blurred_rows_, smoothed_, gx_, gy_, magnitude_;
  cv::Mat edgel_index_;  // CV_32S: index into edgels_ or -1
  std::vector<Edgel> edgels_;
  std::vector<unsigned char> paired_;
};

}  // namespace divcam::rails
