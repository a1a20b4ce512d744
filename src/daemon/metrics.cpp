#include "divcam/daemon/metrics.hpp"

#include <cstdio>

namespace divcam::daemon {
namespace {

// 15 significant digits: a Unix time to the microsecond, and 0.1 still reads 0.1.
void append_number(std::string& out, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.15g", value);
  out += buffer;
}

void gauge_header(std::string& out, const char* name, const char* type, const char* help) {
  out += "# HELP ";
  out += name;
  out += ' ';
  out += help;
  out += "\n# TYPE ";
  out += name;
  out += ' ';
  out += type;
  out += '\n';
}

void single(std::string& out, const char* name, const char* type, const char* help, double value) {
  gauge_header(out, name, type, help);
  out += name;
  out += ' ';
  append_number(out, value);
  out += '\n';
}

}  // namespace

const char* name(DropReason reason) {
  switch (reason) {
    case DropReason::queue_full: return "queue_full";
    case DropReason::not_calibrated: return "not_calibrated";
    case DropReason::processing_error: return "processing_error";
    case DropReason::kCount: break;
  }
  return "unknown";
}

void LatencyHistogram::observe(double seconds) {
  std::size_t i = 0;
  while (i < kBounds.size() && seconds > kBounds[i]) ++i;
  buckets_[i]++;
  count_++;
  sum_ns_ += static_cast<std::uint64_t>(seconds > 0 ? seconds * 1e9 : 0);
}

void LatencyHistogram::render(std::string& out, const std::string& metric,
                              const std::string& help) const {
  gauge_header(out, metric.c_str(), "histogram", help.c_str());
  std::uint64_t cumulative = 0;
  for (std::size_t i = 0; i <= kBounds.size(); ++i) {
    cumulative += buckets_[i].load();
    out += metric + "_bucket{le=\"";
    if (i < kBounds.size()) {
      append_number(out, kBounds[i]);
    } else {
      out += "+Inf";
    }
    out += "\"} " + std::to_string(cumulative) + '\n';
  }
  out += metric + "_sum ";
  append_number(out, static_cast<double>(sum_ns_.load()) * 1e-9);
  out += '\n' + metric + "_count " + std::to_string(count_.load()) + '\n';
}

std::vector<std::pair<std::string, std::uint64_t>> Metrics::drop_counts() const {
  std::vector<std::pair<std::string, std::uint64_t>> counts;
  for (std::size_t i = 0; i < drops.size(); ++i) counts.emplace_back(name(static_cast<DropReason>(i)), drops[i].load());
  counts.emplace_back("source_gap", source_sequence_gaps.load());
  counts.emplace_back("source_corrupt", source_corrupt.load());
  return counts;
}

std::string Metrics::prometheus_text() const {
  std::string out;
  gauge_header(out, "divcam_build_info", "gauge", "The divcamd build that answers; always 1.");
  out += "divcam_build_info{version=\"" DIVCAM_VERSION "\"} 1\n";
  single(out, "divcam_frames_captured_total", "counter", "Frames read from the source.",
         static_cast<double>(frames_captured.load()));
  single(out, "divcam_frames_published_total", "counter", "Frames published to shared memory.",
         static_cast<double>(frames_published.load()));
  single(out, "divcam_rail_measurements_total", "counter", "Rail measurements finished, trusted or not.",
         static_cast<double>(rail_measurements.load()));
  single(out, "divcam_measurements_ok_total", "counter", "Rail measurements with a trusted track distance.",
         static_cast<double>(measurements_ok.load()));
  gauge_header(out, "divcam_frames_dropped_total", "counter", "Frames dropped, by reason.");
  for (const auto& [reason, count] : drop_counts())
    out += "divcam_frames_dropped_total{reason=\"" + reason + "\"} " + std::to_string(count) + '\n';
  single(out, "divcam_source_timeouts_total", "counter", "Reads that timed out.",
         static_cast<double>(source_timeouts.load()));
  single(out, "divcam_source_reconnects_total", "counter", "Times the camera was reopened.",
         static_cast<double>(source_reconnects.load()));
  single(out, "divcam_last_frame_timestamp_seconds", "gauge",
         "When the newest frame was published (Unix time; 0: none yet).",
         static_cast<double>(last_frame_unix_ns.load()) * 1e-9);
  single(out, "divcam_alpha", "gauge", "The division model's alpha in use (Eq. 3).", alpha.load());
  single(out, "divcam_track_distance_meters", "gauge", "Latest track distance (Eq. 28).",
         track_distance_m.load());
  single(out, "divcam_track_distance_sigma_meters", "gauge", "Its standard deviation.",
         track_distance_sigma_m.load());
  capture_to_publish.render(out, "divcam_capture_to_publish_seconds",
                            "From the capture timestamp to the frame's publication.");
  undistort.render(out, "divcam_undistort_seconds", "Undistortion of one frame.");
  measure.render(out, "divcam_measure_seconds", "Rail measurement of one frame.");
  return out;
}

}  // namespace divcam::daemon
