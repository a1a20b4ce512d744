// divcam recordings: MCAP files holding frames as Foxglove's image schemas
// (foxglove_image.hpp) or ROS 2's sensor_msgs/msg/Image (ros2_image.hpp; divcam.RawFrame,
// frame_message.hpp, for formats neither has an encoding for), measurement messages as
// JSON with a JSON Schema, and the calibration as a Metadata record and as
// foxglove.CameraCalibration (foxglove_calibration.hpp). docs/recording-format.md
// describes the layout.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <string_view>

#include "divcam/image/frame.hpp"
#include "divcam/record/foxglove_calibration.hpp"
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

// The schemas a frame channel can carry.
enum class FrameSchema : std::uint8_t {
  raw_image,         // foxglove.RawImage, protobuf
  compressed_image,  // foxglove.CompressedImage, protobuf
  raw_frame,         // divcam.RawFrame, message encoding x-divcam-rawframe
  ros2_image,        // sensor_msgs/msg/Image, cdr
  ros2_compressed_image,  // sensor_msgs/msg/CompressedImage, cdr
};

// The frame schema of a channel: divcam.RawFrame by its message encoding, the Foxglove
// images by a "protobuf" message encoding and a schema of that name and encoding,
// sensor_msgs/msg/Image and CompressedImage by a "cdr" message encoding and a schema of
// that name encoded "ros2msg" or "ros2idl"; nullopt for any other channel.
std::optional<FrameSchema> frame_schema(const Channel& channel, const std::map<std::uint16_t, Schema>& schemas);

// A frame message of any frame schema, decoded in place: `view` points into the message.
struct DecodedFrame {
  image::FrameView view;
  bool red_blue_swapped = false;             // an rgb8 RawImage, read as BGR24 (see ImageMessage)
  std::optional<std::int64_t> timestamp_ns;  // the capture time the message carries
  std::optional<std::uint64_t> sequence;     // divcam.RawFrame's 64-bit sequence
};
// Throws divcam::Error when the message does not decode (frame_message.hpp,
// foxglove_image.hpp say what is checked). `channel` is the message's: a divcam
// CompressedImage channel's metadata `width` and `height` (its first frame's size) are
// the size of a JPEG without a frame header (of a ROS 2 CompressedImage channel's too).
DecodedFrame decode_frame(FrameSchema schema, std::span<const std::uint8_t> message, const Channel& channel);

// The schemas frames are written as (divcam.RawFrame for what neither has an encoding for).
enum class ImageSchemas : std::uint8_t {
  foxglove,  // foxglove.RawImage, foxglove.CompressedImage (MJPEG)
  ros2,      // sensor_msgs/msg/Image, sensor_msgs/msg/CompressedImage (MJPEG)
};

struct RecordingOptions {
  ImageSchemas image_schemas = ImageSchemas::foxglove;
  // Uncompressed frames go to this topic, compressed (MJPEG) frames to
  // "<frame_topic>/compressed" (with metadata `width` and `height`: its first frame's
  // size), divcam.RawFrame frames to "<frame_topic>/rawframe"; each channel is added
  // with its first frame.
  std::string frame_topic{kDefaultFrameTopic};
  std::string frame_id = "camera";  // the Foxglove messages' frame of reference
  McapWriterOptions mcap;
};

class RecordingWriter {
 public:
  explicit RecordingWriter(const std::string& path, RecordingOptions options = {});

  // Stores the frame's bytes exactly as they are (stride padding included), with the
  // capture time info.timestamp_ns (CLOCK_MONOTONIC for live sources) in the message.
  // `log_time_ns` is the MCAP log and publish time: the capture's CLOCK_REALTIME
  // (realtime_at), so that viewers' timelines show the date; without it, the capture time.
  void write_frame(const image::FrameView& frame, const image::FrameInfo& info,
                   std::optional<std::uint64_t> log_time_ns = std::nullopt);

  // A channel of JSON messages validated by `json_schema` (a JSON Schema document; its
  // "title" names the MCAP schema). Returns the channel for write_json.
  std::uint16_t add_json_channel(const std::string& topic, const nlohmann::json& json_schema);
  void write_json(std::uint16_t channel, std::uint64_t time_ns, const nlohmann::json& message);

  // The lens on kCameraInfoTopic (added with its first message), holding from the
  // capture time `timestamp_ns`, logged at `log_time_ns` (as a frame's).
  void write_camera_calibration(const CameraCalibration& calibration, std::int64_t timestamp_ns,
                                std::uint64_t log_time_ns);

  void write_calibration(const StringMap& entries) { write_metadata({std::string(kCalibrationMetadata), entries}); }
  void write_metadata(const Metadata& metadata) { mcap_.write_metadata(metadata); }

  // Writes the frames metadata and the summary; throws divcam::Error on I/O failure.
  void close();

  std::uint64_t frames() const { return frames_; }
  std::uint64_t bytes_written() const { return mcap_.bytes_written(); }

 private:
  std::uint16_t frame_channel(FrameSchema schema, const image::FrameView& first);

  McapWriter mcap_;
  std::string frame_topic_;
  std::string frame_id_;
  ImageSchemas image_schemas_;
  std::map<FrameSchema, std::uint16_t> frame_channels_;
  std::vector<std::uint8_t> prefix_;  // the frame message before the pixels
  std::map<std::uint16_t, std::uint32_t> json_sequences_;
  std::optional<std::uint16_t> camera_info_channel_;
  std::uint32_t camera_info_sequence_ = 0;
  std::uint64_t frames_ = 0;
  std::uint64_t sequence_gaps_ = 0;
  std::uint64_t last_sequence_ = 0;
  std::set<std::string> formats_;
};

// "YUYV 1920x1080"
std::string describe_format(const image::FrameView& frame);

// CLOCK_REALTIME in ns at the CLOCK_MONOTONIC instant `monotonic_ns` (a live source's
// capture time): the realtime clock now, less the monotonic time since.
std::uint64_t realtime_at(std::int64_t monotonic_ns);

// Reads the frames of a recording in file order, from every channel with a
// frame_schema. Damage is reported through the handler (see McapReader); a frame message
// that does not decode is skipped and reported the same way, naming its channel and
// schema. The Foxglove and ROS 2 images carry no 64-bit sequence: theirs is the MCAP
// Message's 32-bit sequence, unwrapped; one that does not advance (a writer that leaves
// it 0) counts up by one. Their capture time is the message's timestamp (the log time
// when it has none).
class RecordingReader {
 public:
  explicit RecordingReader(const std::string& path, ProblemHandler on_problem = {});
  RecordingReader(std::vector<std::uint8_t> bytes, std::string name, ProblemHandler on_problem = {});

  // Copies the next frame into `out` (reusing its storage) and sets out.info; false at
  // the end of the recording's intact data.
  bool next_frame(image::Frame& out);
  void rewind();

  McapReader& mcap() { return mcap_; }
  const McapReader& mcap() const { return mcap_; }
  // Everything reported so far: the container's damage, then undecodable frames.
  std::vector<ReadProblem> problems() const;

 private:
  std::optional<FrameSchema> channel_schema(std::uint16_t channel) const;
  void decode(FrameSchema schema, const MessageView& message, image::Frame& out);
  void report_frame_problem(ReadProblem problem);
  std::uint64_t unwrap_sequence(std::uint32_t sequence);

  McapReader mcap_;
  ProblemHandler on_problem_;
  std::vector<ReadProblem> frame_problems_;
  std::optional<std::uint64_t> last_sequence_;  // of the Foxglove images, unwrapped
  bool delivered_ = false;                      // a frame came out of this reader
};

}  // namespace divcam::record
