#include "node_status.hpp"

#include <cstdio>
#include <nlohmann/json.hpp>

#include "divcam/rails/rail_meter.hpp"

namespace divcam::daemon {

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
                   {"fps", fps_.load()},
                   {"frames_captured", metrics_.frames_captured.load()},
                   {"frames_published", metrics_.frames_published.load()},
                   {"shm", shm_name_}};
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

void NodeStatus::line(char (&text)[256]) const {
  const auto l = lenses_.current();
  const double fps = fps_.load();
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

}  // namespace divcam::daemon
