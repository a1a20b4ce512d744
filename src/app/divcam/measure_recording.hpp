// `divcam measure --record FILE`: the frames measured (grey, as the meter saw them) and
// one measurement per frame on /divcam/track_distance, a JSON channel whose JSON Schema
// (track_distance_schema()) every message follows. docs/recording-format.md describes it.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "divcam/rails/rail_meter.hpp"
#include "divcam/record/recording.hpp"

namespace divcam::cli {

inline constexpr std::string_view kTrackDistanceTopic = "/divcam/track_distance";

// The JSON Schema (draft 2020-12) of the messages, titled "divcam.TrackDistance".
const nlohmann::json& track_distance_schema();

class MeasureRecording {
 public:
  explicit MeasureRecording(const std::string& path);

  // The frame `grey` (CV_8UC1) captured at `t_ns` on its source's clock, and its
  // measurement. Log times are the realtime clock: when the first frame is written, then
  // spaced as the capture times.
  void write(const cv::Mat& grey, std::uint64_t frame, std::int64_t t_ns, const rails::Measurement& m);
  // Writes the summary; throws divcam::Error on I/O failure.
  void close() { writer_.close(); }

 private:
  record::RecordingWriter writer_;
  std::uint16_t channel_;
  std::optional<std::int64_t> log_offset_ns_;  // log time - capture time
};

}  // namespace divcam::cli
