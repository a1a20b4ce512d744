// Bends: what tells a curve (or points) ahead from rails that are simply not there. Rails
// are straight only near the camera, and a straight scene line images to a circle (paper,
// Eq. 8-10): the arc fit takes the straight near part of a rail. Where the track curves, or
// a rail turns off at points, the same head goes on beyond the far end of that part as a
// ridge that leaves the arc ever farther to one side; a straight rail's head goes on along
// the arc, or ends.
#pragma once

#include <span>

#include "divcam/model/normalization.hpp"
#include "divcam/rails/types.hpp"
#include "ridge_detector.hpp"

namespace divcam::rails {

// The rail's own ridge followed beyond the far end (towards the horizon) of its points,
// distances in pixels of the scene plane.
struct Continuation {
  double length_px = 0.0;  // how far beyond the far end it was followed
  // Its distance from the rail's line where it ends: > 0 to the right in the image, seen
  // along the rail away from the camera.
  double offset_px = 0.0;
  // Where it starts (the far end of the rail's points, on its line) and ends, on the scene
  // plane (Eq. 3).
  model::Vec2 start = model::Vec2::Zero(), end = model::Vec2::Zero();
};

// Follows `rail` beyond its far end through `ridges` (the frame's ground points of the
// rail's polarity: below the vanishing point when one was found; `scene` their undistorted
// positions, homogeneous, Eq. 3, the same for every rail of the frame), from point to point
// within `step_tolerance_px` of the course so far, as far as the rail's own length; a gap of
// more than kMaxGapPx ends it.
Continuation continuation(const Rail& rail, std::span<const RidgePoint> ridges, std::span<const model::Vec3> scene,
                          const model::Normalization& normalization, double alpha, double step_tolerance_px);

// Whether the continuation is a bend: followed at least kMinBendLengthPx, and ending more
// than `off_line_px` off the rail's line (beyond the band the fit gathers from).
bool bends_away(const Continuation& continuation, double off_line_px);

// Where a camera's own track enters a cab camera's frame: the rail's nearest point (its
// largest row) in the bottom tenth of the rows and the middle 40 % of the columns.
bool enters_bottom_middle(const Rail& rail, const model::Normalization& normalization);
// Whether a rail reaches the lower half of the rows, as rails on the ground below the
// horizon do (lines in the sky and on the hills do not).
bool on_lower_half(const Rail& rail, const model::Normalization& normalization);

inline constexpr double kMaxGapPx = 12.0;
inline constexpr double kMinBendLengthPx = 20.0;

}  // namespace divcam::rails
