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

#include <array>
#include <opencv2/core.hpp>
#include <optional>
#include <string_view>
#include <vector>

#include "divcam/model/types.hpp"

namespace divcam::rails {

// Which strips are rail heads: polished heads are brighter than the ballast, rusty heads
// of a little-used track often darker; `either` finds both kinds (each point says which).
enum class Polarity { bright, dark, either };
// The polarities' names, in the enum's order: what options and config files say.
inline constexpr std::array<std::string_view, 3> kPolarityNames{"bright", "dark", "either"};
std::string_view name(Polarity polarity);
// One of kPolarityNames; std::nullopt for anything else.
std::optional<Polarity> parse_polarity(std::string_view text);

struct RidgeOptions {
  double blur_sigma_px = 1.0;     // Gaussian pre-smoothing
  float min_gradient = 6.0f;      // grey levels per pixel after smoothing
  double max_width_px = 40.0;     // widest rail head the detector pairs edges across
  double min_opposition = 0.85;   // -cos of the angle between the two edge gradients
  Polarity polarity = Polarity::either;
};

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
  // only edges where mask != 0 are used. Throws divcam::Error for other image types.
  void detect(const cv::Mat& grey, const cv::Mat& mask, std::vector<RidgePoint>& out);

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
  void find_edgels(const cv::Mat& mask);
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
