#include "node_status.hpp"

#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "divcam/rails/rail_meter.hpp"

namespace divcam::daemon {
namespace {

std::optional<double> metadata_number(const capture::SourceInfo& info, const std::string& key) {
  const auto it = info.metadata.find(key);
  if (it == info.metadata.end()) return std::nullopt;
  try {
    return std::stod(it->second);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace


void NodeStatus::set_latest(const RailSummary& summary) {
  std::lock_guard lock(mutex_);
  latest_ = summary;
}

RailSummary NodeStatus::latest() const {
  std::lock_guard lock(mutex_);
  return latest_;
}

std::string NodeStatus::json() const {
  nlohmann::json j{{"source", info_.uri},
                   {"backend", info_.backend},
                   {"width", info_.width},
                   {"height", info_.height},
                   {"fps", metrics_.fps.load()},
                   {"frames_captured", metrics_.frames_captured.load()},
                   {"frames_published", metrics_.frames_published.load()},
                   {"shm", shm_name_}};
  for (const auto& [reason, count] : metrics_.drop_counts()) j["drops"][reason] = count;
  if (const auto l = lenses_.current()) {
    j["alpha"] = l->alpha();
    j["alpha_sigma"] = l->calibration.alpha_sigma;
  }
  lenses_.with_calibration_status([&](const std::string& status) {
    if (!status.empty() && !lenses_.current()) j["calibration"] = status;
  });
  const RailSummary m = latest();
  j["measurement"] = {{"ok", m.ok},
                      {"track_distance_m", m.distance_m},
                      {"sigma_m", m.sigma_m},
                      {"flags", rails::flag_names(m.flags)}};
  return j.dump();
}

std::optional<std::string> NodeStatus::unwell(std::int64_t now_ns) const {
  const std::int64_t last = metrics_.last_frame_monotonic_ns.load();
  if (last == 0) {
    std::string why = "no frame published yet";
    lenses_.with_calibration_status([&](const std::string& status) {
      if (!status.empty() && !lenses_.current()) why += ": " + status;
    });
    return why;
  }
  const double quiet_s = static_cast<double>(now_ns - last) * 1e-9;
  const double allowed_s = std::max(2.0, info_.fps > 0 ? 3.0 / info_.fps : 0.0);
  if (quiet_s <= allowed_s) return std::nullopt;
  char text[96];
  std::snprintf(text, sizeof text, "no frame published for %.1f s", quiet_s);
  return text;
}

void NodeStatus::line(char (&text)[256]) const {
  const auto l = lenses_.current();
  const double fps = metrics_.fps.load();
  const RailSummary m = latest();
  if (l && m.ok) {
    std::snprintf(text, sizeof text, "%.1f fps, alpha %.4f, track distance %.3f +- %.3f m", fps, l->alpha(),
                  m.best_distance_m(), m.sigma_m);
  } else if (l) {
    std::snprintf(text, sizeof text, "%.1f fps, alpha %.4f, no trusted track distance", fps, l->alpha());
  } else {
    lenses_.with_calibration_status([&](const std::string& status) {
      std::snprintf(text, sizeof text, "%s", status.empty() ? "waiting for frames" : status.c_str());
    });
  }
}

NodeSummary NodeStatus::summary() const {
  NodeSummary summary;
  summary.frames_captured = metrics_.frames_captured;
  summary.frames_published = metrics_.frames_published;
  summary.measurements_ok = metrics_.measurements_ok;
  summary.rail_measurements = metrics_.rail_measurements;
  summary.drops = metrics_.drop_counts();
  if (const auto l = lenses_.current()) {
    summary.alpha = l->alpha();
    summary.alpha_sigma = l->calibration.alpha_sigma;
  }
  if (const RailSummary newest = latest(); newest.ok || newest.filtered_distance_m) {
    summary.track_distance_m = newest.best_distance_m();
    summary.sigma_m = newest.sigma_m;
  }
  summary.truth_alpha = metadata_number(info_, "truth.alpha");
  summary.truth_track_distance_m = metadata_number(info_, "truth.track_distance_m");
  return summary;
}

std::string NodeSummary::text() const {
  auto number = [](const std::optional<double>& v, const char* format) {
    if (!v) return std::string("none");
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, format, *v);
    return std::string(buffer);
  };
  std::string out;
  out += "stopped: " + stop_reason + "\n";
  out += "frames: " + std::to_string(frames_captured) + " captured, " + std::to_string(frames_published) +
         " published\n";
  out += "rails: " + std::to_string(rail_measurements) + " measured, " + std::to_string(measurements_ok) +
         " with a trusted distance\n";
  out += "drops:";
  for (const auto& [reason, count] : drops) out += " " + reason + "=" + std::to_string(count);
  out += "\nalpha: " + number(alpha, "%.5f");
  if (alpha_sigma) out += " +- " + number(alpha_sigma, "%.5f");
  if (truth_alpha) out += " (truth " + number(truth_alpha, "%.5f") + ")";
  out += "\ntrack distance: " + number(track_distance_m, "%.4f m");
  if (sigma_m) out += " +- " + number(sigma_m, "%.4f m");
  if (truth_track_distance_m) out += " (truth " + number(truth_track_distance_m, "%.4f m") + ")";
  return out + "\n";
}

}  // namespace divcam::daemon
