// The apriltag library's own detector run on a rendered board, independently of divcam's
// calibration (which has its own detector): each tag's id and corners, in board.hpp's order.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <vector>

#include "divcam/board/board.hpp"

namespace divcam::synth::testing {

struct FoundTag {
  int id = 0;
  std::array<board::Vec2, 4> corners;
};

// One pass of apriltag (one thread, default settings) with the board's detection family
// over the 8-bit grey image as given.
std::vector<FoundTag> apriltag_tags(const cv::Mat& grey, const board::BoardSpec& spec);

}  // namespace divcam::synth::testing
