// divcam recordings: MCAP files holding raw frames (frame_message.hpp), measurement
// messages as JSON with a JSON Schema, and the calibration as a Metadata record.
// docs/recording-format.md describes the layout.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <string_view>

#include "divcam/image/frame.hpp"
#include "divcam/record/mcap_reader.hpp"
#include "divcam/record/mcap_writer.hpp"

namespace divcam::record {

inline constexpr std::string_view kDefaultFrameTopic = "/divcam/frames";
inline constexpr std::string_view kCalibrationMetadata = "divcam.calibration";
// What the recorded source reported about itself (capture::SourceInfo::metadata, e.g. a
// synthetic scene's ground truth); a replay reports it again.
inline constexpr std::string_view kSourceMetadata = "divcam.source";
// Written at close: the formats the frames had ("YUYV 1920x1080", comma-separated) and
// the sequence gaps seen, so that `divcam info` need not read a single frame.
inline constexpr std::string_view kFramesMetadata = "divcam.frames";

struct RecordingOptions {
  std::string frame_topic{kDefaultFrameTopic};
  McapWriterOptions mcap;
};

class RecordingWriter {
 public:
  explicit RecordingWriter(const std::string& path, RecordingOptions options = {});

  // Stores the frame's bytes exactly as they are (stride padding included).
  void write_frame(const image::FrameView& frame, const image::FrameInfo& info);

  // A channel of JSON messages validated by `json_schema` (a JSON Schema document; its
  // "title" names the MCAP schema). Returns the channel for write_json.
  std::uint16_t add_json_channel(const std::string& topic, const nlohmann::json& json_schema);
  void write_json(std::uint16_t channel, std::uint64_t time_ns, const nlohmann::json& message);

  void write_calibration(const StringMap& entries) { write_metadata({std::string(kCalibrationMetadata), entries}); }
  void write_metadata(const Metadata& metadata) { mcap_.write_metadata(metadata); }

  // Writes the frames metadata and the summary; throws divcam::Error on I/O failure.
  void close();

  std::uint64_t frames() const { return frames_; }
  std::uint64_t bytes_written() const { return mcap_.bytes_written(); }

 private:
  McapWriter mcap_;
  std::uint16_t frame_channel_ = 0;
  std::map<std::uint16_t, std::uint32_t> json_sequences_;
  std::uint64_t frames_ = 0;
  std::uint64_t sequence_gaps_ = 0;
  std::uint64_t last_sequence_ = 0;
  std::set<std::string> formats_;
};

// "YUYV 1920x1080"
std::string describe_format(const image::FrameView& frame);

// Reads the frames of a recording in file order, from every channel whose message
// encoding is kFrameEncoding. Damage is reported through the handler (see McapReader);
// a frame message that does not decode is skipped and reported the same way.
class RecordingReader {
 public:
  explicit RecordingReader(const std::string& path, ProblemHandler on_problem = {});
  RecordingReader(std::vector<std::uint8_t> bytes, std::string name, ProblemHandler on_problem = {});

  // Copies the next frame into `out` (reusing its storage) and sets out.info; false at
  // the end of the recording's intact data.
  bool next_frame(image::Frame& out);
  void rewind() { mcap_.rewind(); }

  McapReader& mcap() { return mcap_; }
  const McapReader& mcap() const { return mcap_; }
  // Everything reported so far: the container's damage, then undecodable frames.
  std::vector<ReadProblem> problems() const;

 private:
  bool is_frame_channel(std::uint16_t channel) const;
  McapReader mcap_;
  ProblemHandler on_problem_;
  std::vector<ReadProblem> frame_problems_;
};

}  // namespace divcam::record
