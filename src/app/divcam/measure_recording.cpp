#include "measure_recording.hpp"

#include <chrono>

#include "divcam/rails/measurement_json.hpp"

namespace divcam::cli {

const nlohmann::json& track_distance_schema() {
  static const nlohmann::json schema = [] {
    const nlohmann::json number_or_null = {{"type", {"number", "null"}}};
    return nlohmann::json{
        {"$schema", "https://json-schema.org/draft/2020-12/schema"},
        {"title", "divcam.TrackDistance"},
        {"description", "The distance between the camera's track and its neighbour in one frame (Eq. 28)"},
        {"type", "object"},
        {"properties",
         {{"timestamp",
           {{"type", "object"},
            {"description", "capture time on the source's clock"},
            {"properties",
             {{"sec", {{"type", "integer"}, {"minimum", 0}}},
              {"nsec", {{"type", "integer"}, {"minimum", 0}, {"maximum", 999999999}}}}},
            {"required", {"sec", "nsec"}}}},
          {"frame", {{"type", "integer"}, {"minimum", 0}}},
          {"ok", {{"type", "boolean"}, {"description", "a distance was measured and is trusted"}}},
          {"flags", {{"type", "array"}, {"items", {{"type", "string"}}}}},
          {"track_distance_m", number_or_null},
          {"sigma_m", number_or_null},
          {"filtered_distance_m", number_or_null},
          {"q", {{"type", "number"}}},
          {"tracked", {{"type", "boolean"}}}}},
        {"required",
         {"timestamp", "frame", "ok", "flags", "track_distance_m", "sigma_m", "filtered_distance_m", "q", "tracked"}}};
  }();
  return schema;
}

MeasureRecording::MeasureRecording(const std::string& path)
    : writer_(path), channel_(writer_.add_json_channel(std::string(kTrackDistanceTopic), track_distance_schema())) {}

void MeasureRecording::write(const cv::Mat& grey, std::uint64_t frame, std::int64_t t_ns,
                             const rails::Measurement& m) {
  if (!log_offset_ns_)
    log_offset_ns_ = std::chrono::duration_cast<std::chrono::nanoseconds>(
                         std::chrono::system_clock::now().time_since_epoch())  // CLOCK_REALTIME
                         .count() -
                     t_ns;
  const auto log_time = static_cast<std::uint64_t>(t_ns + *log_offset_ns_);
  const cv::Mat rows = grey.isContinuous() ? grey : grey.clone();
  const image::FrameView view{image::PixelFormat::GREY, rows.cols, rows.rows, rows.step[0],
                              {rows.data, rows.step[0] * static_cast<std::size_t>(rows.rows)}};
  writer_.write_frame(view, {t_ns, frame}, log_time);
  const auto full = rails::to_json(m, frame, t_ns);
  nlohmann::json message{{"timestamp", {{"sec", t_ns / 1'000'000'000}, {"nsec", t_ns % 1'000'000'000}}}};
  for (const char* key : {"frame", "ok", "flags", "track_distance_m", "sigma_m", "filtered_distance_m", "q", "tracked"})
    message[key] = full[key];
  writer_.write_json(channel_, log_time, message);
}

}  // namespace divcam::cli
