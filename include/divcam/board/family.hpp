// The apriltag library's tag families, as the board layouts need them.
#pragma once

#include <apriltag/apriltag.h>

#include <memory>

#include "divcam/board/board.hpp"

namespace divcam::board {

// The library's family data (codes, bit_x/bit_y, width_at_border, total_width,
// reversed_border), created once and shared; read-only.
const apriltag_family_t& apriltag_family(TagFamily family);

// A family the apriltag detector can decode this board's tags with: a copy of the stock
// family for the standard style; for Kalibr's 2-cell border the same codes with the bit
// positions moved in by one cell and width_at_border = 10, built at run time (the stock
// tag36h11 does not decode Kalibr tags). Each call returns a fresh struct, because the
// detector stores its decode tables inside the family (apriltag.h: "Do not use the same
// apriltag_family instance in more than one implementation"); it must outlive the detector.
std::shared_ptr<apriltag_family_t> detection_family(const BoardSpec& spec);

}  // namespace divcam::board
