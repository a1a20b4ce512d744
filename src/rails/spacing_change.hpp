// How the spacing of two tracks changes across the view. Eq. 28 takes the four rails for
// parallel lines of the ground: their scene lines meet in one point, and the cross-ratio
// of the four points where any transversal crosses them is theirs (Eq. 21-23). Tracks that
// converge or diverge (points, a crossover, a station throat) meet in no common point. The
// cross-ratio on a transversal then gives the spacing on the ground line beneath it, and d
// from all four lines made concurrent is an extrapolation (on renders, to the spacing
// beneath the camera or between that and the nearest one in view) whose error the lines'
// noise does not cover. The meter measures the spacing on the transversals through the near and the far
// end of the stretch where all four rails are seen, and counts the change between them
// into sigma: a spacing that changes evenly by D across the view spreads by D / sqrt(12)
// about its mean.
#pragma once

#include <array>
#include <optional>
#include <span>

#include "divcam/model/normalization.hpp"
#include "divcam/rails/types.hpp"

namespace divcam::rails {

struct SpacingChange {
  // The spacing on the far transversal minus that on the near one; NaN where Eq. 28 gives
  // no spacing on one of them (the four lines cross or change order between the two).
  double change_m = 0.0;
  // First-order standard deviation of change_m, from the lines' covariances; NaN where a
  // step of the propagation leaves Eq. 28 undefined.
  double sigma_m = 0.0;
  // The standard deviation of the spacing over the view, change_m's own noise taken out:
  // sqrt(max(0, change_m^2 - sigma_m^2) / 12) (sigma_m NaN counts as 0), infinite for a NaN
  // change_m.
  double spread_m() const;
};

// The four rails `order` (indices into `rails`, across the two tracks) on the two
// transversals parallel to the
// horizon (the scene-plane rows turned by roll_deg) through the nearest and the farthest
// depth at which all four have ridge points, the far one no farther than where a track's
// heads image 1 px wide (its gauge 21 px). Beneath such
// a transversal lies a ground line across the camera's heading. std::nullopt where the
// tracks are seen at no common depth that near.
std::optional<SpacingChange> spacing_change(std::span<const Rail> rails, const std::array<int, 4>& order,
                                            const model::Normalization& normalization, double alpha, double gauge_m,
                                            double roll_deg);

}  // namespace divcam::rails
