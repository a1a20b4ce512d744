#include "divcam/rails/measurement_json.hpp"

namespace divcam::rails {
namespace {

nlohmann::json vector_json(const model::Vec3& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json rail_json(const Rail& rail, std::size_t max_points) {
  nlohmann::json covariance = nlohmann::json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) covariance.push_back(rail.center_covariance(r, c));
  nlohmann::json points = nlohmann::json::array();
  const std::size_t n = rail.points_px.size();
  const std::size_t step = max_points == 0 || n <= max_points ? 1 : (n + max_points - 1) / max_points;
  for (std::size_t i = 0; i < n; i += step) points.push_back({rail.points_px[i].x(), rail.points_px[i].y()});
  return {{"center", vector_json(rail.center)},
          {"center_covariance", covariance},
          {"line", vector_json(rail.line)},
          {"rms_px", rail.rms_px},
          {"extent_px", rail.extent_px},
          {"width_px", rail.width_px},
          {"point_count", n},
          {"effective_points", rail.effective_points},
          {"points", points}};
}

nlohmann::json pair_json(const PairMeasurement& p) {
  nlohmann::json out{{"left_track", p.left_track},
                     {"right_track", p.right_track},
                     {"ok", p.ok},
                     {"flags", flag_names(p.flags)},
                     {"track_distance_m", nullptr},
                     {"sigma_m", nullptr},
                     {"q", p.q},
                     {"gauge_tilt_deg", nullptr},
                     {"spacing_change_m", nullptr},
                     {"spacing_change_sigma_m", nullptr},
                     {"track_widths", nullptr}};
  if (!(p.flags & kNonPositiveQ)) {  // a real distance, trusted or not (flags)
    out["track_distance_m"] = p.distance_m;
    out["sigma_m"] = p.sigma_m;
  }
  if (p.gauge_tilt_deg) out["gauge_tilt_deg"] = *p.gauge_tilt_deg;
  if (p.spacing_change_m) out["spacing_change_m"] = *p.spacing_change_m;
  if (p.spacing_change_sigma_m) out["spacing_change_sigma_m"] = *p.spacing_change_sigma_m;
  if (p.track_widths) out["track_widths"] = *p.track_widths;
  return out;
}

}  // namespace

nlohmann::json to_json(const Measurement& m, std::uint64_t frame, std::int64_t t_ns, std::size_t max_points) {
  nlohmann::json rails = nlohmann::json::array();
  for (const Rail& rail : m.rails) rails.push_back(rail_json(rail, max_points));
  nlohmann::json other_rails = nlohmann::json::array();
  for (const Rail& rail : m.other_rails) other_rails.push_back(rail_json(rail, max_points));
  nlohmann::json pairs = nlohmann::json::array();
  for (const PairMeasurement& pair : m.pairs) pairs.push_back(pair_json(pair));
  nlohmann::json out{{"frame", frame},
                     {"t_ns", t_ns},
                     {"ok", m.ok},
                     {"flags", flag_names(m.flags)},
                     {"track_distance_m", nullptr},
                     {"sigma_m", nullptr},
                     {"filtered_distance_m", nullptr},
                     {"q", m.q},
                     {"concurrency_deg", m.concurrency_deg},
                     {"gauge_tilt_deg", nullptr},
                     {"spacing_change_m", nullptr},
                     {"spacing_change_sigma_m", nullptr},
                     {"tracked", m.tracked},
                     {"curve_ahead", m.curve_ahead},
                     {"rails", rails},
                     {"pairs", pairs},
                     {"measured_pair", m.measured_pair >= 0 ? nlohmann::json(m.measured_pair) : nlohmann::json(nullptr)},
                     {"reference_track",
                      m.reference_track >= 0 ? nlohmann::json(m.reference_track) : nlohmann::json(nullptr)},
                     {"other_rails", other_rails}};
  if (m.ok) {
    out["track_distance_m"] = m.distance_m;
    out["sigma_m"] = m.sigma_m;
  }
  if (m.gauge_tilt_deg) out["gauge_tilt_deg"] = *m.gauge_tilt_deg;
  if (m.spacing_change_m) out["spacing_change_m"] = *m.spacing_change_m;
  if (m.spacing_change_sigma_m) out["spacing_change_sigma_m"] = *m.spacing_change_sigma_m;
  if (m.filtered_distance_m) out["filtered_distance_m"] = *m.filtered_distance_m;
  return out;
}

}  // namespace divcam::rails
