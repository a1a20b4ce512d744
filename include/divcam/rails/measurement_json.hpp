// The JSON form of a measurement, as `divcam measure --json` prints it: one object per
// frame.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>

#include "divcam/rails/rail_meter.hpp"

namespace divcam::rails {

// {frame, t_ns, ok, flags: [names], track_distance_m, sigma_m, filtered_distance_m, q,
//  concurrency_deg, gauge_tilt_deg, tracked, rails: [{center: [n_x, n_y, s], center_covariance: [9],
//  line: [a, b, c], rms_px, extent_px, width_px, point_count, effective_points,
//  points: [[u, v], ...]}], pairs: [{left_track, right_track, ok, flags, track_distance_m,
//  sigma_m, q, gauge_tilt_deg}], measured_pair, reference_track, other_rails: [rails as above]}.
// `rails` and the top-level distance are those of pairs[measured_pair]; tracks are numbered
// left to right, other_rails holds two per track outside the measured pair.
// The top-level track_distance_m and sigma_m are null unless ok; a pair's whenever its q
// gives a real distance, its flags saying whether to trust it. `max_points` caps the points listed
// per rail (evenly subsampled); 0 lists all.
nlohmann::json to_json(const Measurement& measurement, std::uint64_t frame, std::int64_t t_ns,
                       std::size_t max_points = 0);

}  // namespace divcam::rails
