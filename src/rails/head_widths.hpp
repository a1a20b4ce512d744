// Head widths: what tells a rail from another long straight edge beside the track (a
// platform's top edge, the top of a wall, a kerb). Every rail of the frame has the same
// head, and on level ground one image row is one depth, so at the same rows a neighbour's
// rail images about as wide as the camera's own rails: narrower where it is seen more
// obliquely, somewhat wider where the side of its head catches the light, the blur the same
// on both. A platform's or wall's edge is a strip of another width altogether.
#pragma once

#include <optional>
#include <utility>
#include <vector>

#include "divcam/rails/types.hpp"

namespace divcam::rails {

class HeadWidths {
 public:
  // The widths of the reference rails (the camera's track) by row.
  void set_reference(const Rail& left, const Rail& right);
  // The median, over the rail's points with at least three reference points within
  // kRowWindowPx rows, of its width over theirs (their median); std::nullopt with fewer than
  // kMinPoints such points.
  std::optional<double> ratio(const Rail& rail);

  static constexpr double kRowWindowPx = 4.0;
  static constexpr std::size_t kMinPoints = 10;

 private:
  std::vector<std::pair<double, float>> reference_;  // (row, width), by row
  std::vector<float> near_;                          // work buffers of ratio()
  std::vector<double> ratios_;
};

}  // namespace divcam::rails
