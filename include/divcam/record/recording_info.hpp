// What `divcam info` shows about a recording: its streams, frame count, duration, frame
// formats and metadata (the calibration among it). Read from the summary section when the
// file has an intact one (instant, whatever the file's size); otherwise, for a truncated
// file, by scanning the data section.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "divcam/record/mcap_reader.hpp"

namespace divcam::record {

struct StreamInfo {
  std::uint16_t channel_id = 0;
  std::string topic;
  std::string message_encoding;
  std::string schema_name;
  std::string schema_encoding;
  std::uint64_t messages = 0;
};

struct RecordingInfo {
  std::string path;
  std::uint64_t file_bytes = 0;
  std::string library;           // the writer, from the Header record
  bool from_summary = false;     // false: the data section was scanned
  std::vector<StreamInfo> streams;
  std::uint64_t frames = 0;      // messages on frame channels
  std::uint64_t messages = 0;    // on all channels
  std::uint64_t start_ns = 0;    // earliest and latest message log time
  std::uint64_t end_ns = 0;
  std::vector<std::string> formats;  // "YUYV 1920x1080"
  std::vector<Metadata> metadata;
  std::vector<ReadProblem> problems;

  double duration_seconds() const { return messages == 0 ? 0.0 : static_cast<double>(end_ns - start_ns) * 1e-9; }
};

// Throws divcam::Error when the file cannot be read or is not MCAP.
RecordingInfo inspect_recording(const std::string& path);

}  // namespace divcam::record
