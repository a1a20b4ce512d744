// Which four of the detected rails are the two tracks (paper, Sec. 4.9-4.10).
//
// The four rails are parallel lines of the ground plane, so their scene-plane lines are
// concurrent (they meet in the vanishing point) and their circle centres collinear.
// Ordered across the tracks, rails 1, 2 and 3, 4 are the pairs spaced by the gauge, and
// d = sqrt((m1, m4; m3, m2)) g (Eq. 28). Other straight edges (sleepers, kerbs, road
// markings) fail the concurrency test, cover short arcs or give an implausible distance.
#pragma once

#include <array>
#include <optional>
#include <span>

#include "divcam/model/normalization.hpp"
#include "divcam/model/rail_distance.hpp"
#include "divcam/rails/rail_fit.hpp"

namespace divcam::rails {

struct SelectionOptions {
  double gauge_m = 1.5;
  double min_distance_m = 2.0;     // plausible track distances, in the unit of the gauge
  double max_distance_m = 12.0;
  double max_concurrency_deg = 1.0;  // a rail's angle off the common vanishing point
  // Rails lie on the ground, below the horizon: their points lie below (larger image rows
  // than) the vanishing point whenever that point is within a few image sizes. Rejects
  // overhead wires, which are concurrent with the rails too. Off for a camera mounted
  // upside down.
  bool ground_below_vanishing_point = true;
};

struct TrackSelection {
  // Indices into the candidates, in order across the tracks, left to right in the image.
  std::array<int, 4> rails;
  model::RailDistance distance;
  // The largest angle (degrees) by which a rail misses the common vanishing point: between
  // its scene-plane line and the line from its point centroid to that point.
  double concurrency_deg = 0.0;
};

// The best four candidates: concurrent within max_concurrency_deg, q > 0 with a distance
// in range, and the most ridge points among those. std::nullopt if no four qualify.
std::optional<TrackSelection> select_tracks(std::span<const Rail> candidates, const model::Normalization& normalization,
                                            double alpha, const SelectionOptions& options);

// The four rails `chosen` sorted across the tracks (by where they cross a transversal
// through their centroid, perpendicular to the direction of the vanishing point) and
// measured: Eq. 28 with sigma, and their concurrency error.
TrackSelection measure_tracks(std::span<const Rail> rails, const std::array<int, 4>& chosen,
                              const model::Normalization& normalization, double alpha, double gauge_m);

}  // namespace divcam::rails
