#include "divcam/record/recording.hpp"

#include <algorithm>
#include <charconv>
#include <ctime>
#include <string>

#include "divcam/core/error.hpp"
#include "divcam/record/foxglove_image.hpp"
#include "divcam/record/frame_message.hpp"
#include "divcam/record/ros2_image.hpp"

namespace divcam::record {
namespace {

std::span<const std::uint8_t> as_bytes(std::string_view text) {
  return {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()};
}

std::string join(const std::set<std::string>& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : ",") + item;
  return out;
}

std::string describe_channel(const Channel& channel, const std::map<std::uint16_t, Schema>& schemas) {
  const auto schema = schemas.find(channel.schema_id);
  return "channel " + std::to_string(channel.id) + " '" + channel.topic + "' (schema '" +
         (schema == schemas.end() ? std::string("none") : schema->second.name) + "', message encoding '" +
         channel.message_encoding + "')";
}

}  // namespace

std::optional<FrameSchema> frame_schema(const Channel& channel, const std::map<std::uint16_t, Schema>& schemas) {
  if (channel.message_encoding == kFrameEncoding) return FrameSchema::raw_frame;
  const auto schema = schemas.find(channel.schema_id);
  if (channel.message_encoding == kCdrEncoding) {
    // rosbag2 writes the schema as ros2msg, or as ros2idl for types defined in IDL: the
    // same CDR on the wire.
    if (schema == schemas.end() ||
        (schema->second.encoding != kRos2MsgEncoding && schema->second.encoding != "ros2idl"))
      return std::nullopt;
    if (schema->second.name == kRos2ImageSchemaName) return FrameSchema::ros2_image;
    if (schema->second.name == kRos2CompressedImageSchemaName) return FrameSchema::ros2_compressed_image;
    return std::nullopt;
  }
  if (channel.message_encoding != kProtobufEncoding) return std::nullopt;
  if (schema == schemas.end() || schema->second.encoding != kProtobufEncoding) return std::nullopt;
  if (schema->second.name == kRawImageSchemaName) return FrameSchema::raw_image;
  if (schema->second.name == kCompressedImageSchemaName) return FrameSchema::compressed_image;
  return std::nullopt;
}

DecodedFrame decode_frame(FrameSchema schema, std::span<const std::uint8_t> message, const Channel& channel) {
  switch (schema) {
    case FrameSchema::raw_frame: {
      const auto frame = decode_frame_message(message);
      return {frame.view, false, frame.info.timestamp_ns, frame.info.sequence};
    }
    case FrameSchema::raw_image: {
      const auto image = decode_raw_image(message);
      return {image.view, image.red_blue_swapped, image.timestamp_ns, std::nullopt};
    }
    case FrameSchema::ros2_image: {
      const auto image = decode_ros2_image(message);
      return {image.view, image.red_blue_swapped, image.timestamp_ns, std::nullopt};
    }
    case FrameSchema::compressed_image:
    case FrameSchema::ros2_compressed_image: break;
  }
  std::optional<ImageSize> headerless;
  const auto width = channel.metadata.find("width");
  const auto height = channel.metadata.find("height");
  if (width != channel.metadata.end() && height != channel.metadata.end()) {
    ImageSize size;
    const auto parse = [](const std::string& text, std::uint32_t& out) {
      const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), out);
      return error == std::errc{} && end == text.data() + text.size();
    };
    if (parse(width->second, size.width) && parse(height->second, size.height)) headerless = size;
  }
  const auto image = schema == FrameSchema::compressed_image ? decode_compressed_image(message, headerless)
                                                             : decode_ros2_compressed_image(message, headerless);
  return {image.view, false, image.timestamp_ns, std::nullopt};
}

std::string describe_format(const image::FrameView& frame) {
  return std::string(image::name(frame.format)) + " " + std::to_string(frame.width) + "x" +
         std::to_string(frame.height);
}

RecordingWriter::RecordingWriter(const std::string& path, RecordingOptions options)
    : mcap_(path, std::move(options.mcap)),
      frame_topic_(std::move(options.frame_topic)),
      frame_id_(std::move(options.frame_id)),
      image_schemas_(options.image_schemas) {}

std::uint16_t RecordingWriter::frame_channel(FrameSchema schema, const image::FrameView& first) {
  if (const auto it = frame_channels_.find(schema); it != frame_channels_.end()) return it->second;
  std::uint16_t channel = 0;
  switch (schema) {
    case FrameSchema::raw_image:
      channel = mcap_.add_channel(frame_topic_, std::string(kProtobufEncoding),
                                  mcap_.add_schema(std::string(kRawImageSchemaName), std::string(kProtobufEncoding),
                                                   raw_image_schema()));
      break;
    case FrameSchema::ros2_image:
      channel = mcap_.add_channel(frame_topic_, std::string(kCdrEncoding),
                                  mcap_.add_schema(std::string(kRos2ImageSchemaName), std::string(kRos2MsgEncoding),
                                                   as_bytes(ros2_image_schema())));
      break;
    case FrameSchema::compressed_image:
    case FrameSchema::ros2_compressed_image: {
      const bool ros2 = schema == FrameSchema::ros2_compressed_image;
      const auto schema_id =
          ros2 ? mcap_.add_schema(std::string(kRos2CompressedImageSchemaName), std::string(kRos2MsgEncoding),
                                  as_bytes(ros2_compressed_image_schema()))
               : mcap_.add_schema(std::string(kCompressedImageSchemaName), std::string(kProtobufEncoding),
                                  compressed_image_schema());
      channel = mcap_.add_channel(frame_topic_ + "/compressed",
                                  std::string(ros2 ? kCdrEncoding : kProtobufEncoding), schema_id,
                                  {{"width", std::to_string(first.width)}, {"height", std::to_string(first.height)}});
      break;
    }
    case FrameSchema::raw_frame:
      channel = mcap_.add_channel(frame_topic_ + "/rawframe", std::string(kFrameEncoding),
                                  mcap_.add_schema(std::string(kFrameSchemaName), std::string(kFrameEncoding),
                                                   as_bytes(frame_schema_text())));
      break;
  }
  frame_channels_[schema] = channel;
  return channel;
}

std::uint64_t realtime_at(std::int64_t monotonic_ns) {
  const auto ns = [](clockid_t clock) {
    timespec t{};
    clock_gettime(clock, &t);
    return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
  };
  const std::int64_t realtime = ns(CLOCK_REALTIME);
  return static_cast<std::uint64_t>(std::max<std::int64_t>(realtime - (ns(CLOCK_MONOTONIC) - monotonic_ns), 0));
}

void RecordingWriter::write_frame(const image::FrameView& frame, const image::FrameInfo& info,
                                  std::optional<std::uint64_t> log_time_ns) {
  if (info.timestamp_ns < 0)
    throw Error("cannot record a frame with the negative timestamp " + std::to_string(info.timestamp_ns) + " ns");
  if (frames_ > 0 && info.sequence > last_sequence_ + 1) sequence_gaps_ += info.sequence - last_sequence_ - 1;
  last_sequence_ = info.sequence;
  FrameSchema schema = FrameSchema::raw_frame;
  if (image::is_compressed(frame.format) && image_schemas_ == ImageSchemas::ros2) {
    schema = FrameSchema::ros2_compressed_image;
    encode_ros2_image_prefix(frame, info.timestamp_ns, frame_id_, prefix_);
  } else if (image::is_compressed(frame.format)) {
    schema = FrameSchema::compressed_image;
    encode_image_prefix(frame, info.timestamp_ns, frame_id_, prefix_);
  } else if (image_schemas_ == ImageSchemas::ros2 && ros2_image_encoding(frame)) {
    schema = FrameSchema::ros2_image;
    encode_ros2_image_prefix(frame, info.timestamp_ns, frame_id_, prefix_);
  } else if (image_schemas_ == ImageSchemas::foxglove && raw_image_encoding(frame)) {
    schema = FrameSchema::raw_image;
    encode_image_prefix(frame, info.timestamp_ns, frame_id_, prefix_);
  } else {
    const auto header = encode_frame_header(frame, info);
    prefix_.assign(header.begin(), header.end());
  }
  const std::span<const std::uint8_t> parts[] = {prefix_, frame.data};
  const auto time = log_time_ns.value_or(static_cast<std::uint64_t>(info.timestamp_ns));
  // MCAP's sequence is 32 bits (a divcam.RawFrame header keeps all 64).
  mcap_.write_message(frame_channel(schema, frame), static_cast<std::uint32_t>(info.sequence), time, time, parts);
  formats_.insert(describe_format(frame));
  ++frames_;
}

std::uint16_t RecordingWriter::add_json_channel(const std::string& topic, const nlohmann::json& json_schema) {
  const std::string name = json_schema.is_object() && json_schema.contains("title") && json_schema["title"].is_string()
                               ? json_schema["title"].get<std::string>()
                               : topic;
  const auto schema = mcap_.add_schema(name, "jsonschema", as_bytes(json_schema.dump()));
  const auto channel = mcap_.add_channel(topic, "json", schema);
  json_sequences_[channel] = 0;
  return channel;
}

void RecordingWriter::write_json(std::uint16_t channel, std::uint64_t time_ns, const nlohmann::json& message) {
  const auto sequence = json_sequences_.find(channel);
  if (sequence == json_sequences_.end())
    throw Error("channel " + std::to_string(channel) + " is not a JSON channel of this recording");
  const std::string text = message.dump();
  mcap_.write_message(channel, sequence->second++, time_ns, time_ns, as_bytes(text));
}

void RecordingWriter::write_camera_calibration(const CameraCalibration& calibration, std::int64_t timestamp_ns,
                                               std::uint64_t log_time_ns) {
  if (timestamp_ns < 0)
    throw Error("cannot record a camera calibration at the negative time " + std::to_string(timestamp_ns) + " ns");
  if (!camera_info_channel_)
    camera_info_channel_ = mcap_.add_channel(
        std::string(kCameraInfoTopic), std::string(kProtobufEncoding),
        mcap_.add_schema(std::string(kCameraCalibrationSchemaName), std::string(kProtobufEncoding),
                         camera_calibration_schema()));
  std::vector<std::uint8_t> message;
  encode_camera_calibration(calibration, timestamp_ns, frame_id_, message);
  mcap_.write_message(*camera_info_channel_, camera_info_sequence_++, log_time_ns, log_time_ns, message);
}

void RecordingWriter::close() {
  mcap_.write_metadata({std::string(kFramesMetadata),
                        {{"formats", join(formats_)}, {"sequence_gaps", std::to_string(sequence_gaps_)}}});
  mcap_.close();
}

RecordingReader::RecordingReader(const std::string& path, ProblemHandler on_problem)
    : mcap_(path, on_problem), on_problem_(std::move(on_problem)) {}

RecordingReader::RecordingReader(std::vector<std::uint8_t> bytes, std::string name, ProblemHandler on_problem)
    : mcap_(std::move(bytes), std::move(name), on_problem), on_problem_(std::move(on_problem)) {}

std::optional<FrameSchema> RecordingReader::channel_schema(std::uint16_t channel) const {
  const auto it = mcap_.channels().find(channel);
  if (it == mcap_.channels().end()) return std::nullopt;
  return frame_schema(it->second, mcap_.schemas());
}

void RecordingReader::rewind() {
  mcap_.rewind();
  last_sequence_.reset();
}

std::uint64_t RecordingReader::unwrap_sequence(std::uint32_t sequence) {
  if (!last_sequence_) return *(last_sequence_ = sequence);
  const std::uint32_t step = sequence - static_cast<std::uint32_t>(*last_sequence_);
  *last_sequence_ += step == 0 || step >= (std::uint32_t{1} << 31) ? 1 : step;
  return *last_sequence_;
}

void RecordingReader::decode(FrameSchema schema, const MessageView& message, image::Frame& out) {
  const auto frame = decode_frame(schema, message.data, mcap_.channels().at(message.channel_id));
  if (!frame.timestamp_ns && message.log_time > static_cast<std::uint64_t>(INT64_MAX))
    throw Error("the message has no timestamp and its log time " + std::to_string(message.log_time) +
                " ns is beyond 2262");
  out.assign(frame.view.format, frame.view.width, frame.view.height, frame.view.stride, frame.view.data);
  if (frame.red_blue_swapped)
    for (int y = 0; y < out.height(); ++y)
      for (std::uint8_t *p = out.row(y), *end = p + 3 * out.width(); p < end; p += 3) std::swap(p[0], p[2]);
  out.info.timestamp_ns = frame.timestamp_ns.value_or(static_cast<std::int64_t>(message.log_time));
  out.info.sequence = frame.sequence ? *frame.sequence : unwrap_sequence(message.sequence);
}

void RecordingReader::report_frame_problem(ReadProblem problem) {
  const bool known = std::any_of(frame_problems_.begin(), frame_problems_.end(), [&](const auto& p) {
    return p.offset == problem.offset && p.message == problem.message;
  });
  if (known) return;  // met again on a later pass of a loop
  frame_problems_.push_back(std::move(problem));
  if (on_problem_) on_problem_(frame_problems_.back());
}

bool RecordingReader::next_frame(image::Frame& out) {
  MessageView message;
  while (mcap_.next(message)) {
    const auto schema = channel_schema(message.channel_id);
    if (!schema) continue;
    try {
      decode(*schema, message, out);
      delivered_ = true;
      return true;
    } catch (const Error& e) {
      report_frame_problem({message.offset, "a frame message on " +
                                                describe_channel(mcap_.channels().at(message.channel_id),
                                                                 mcap_.schemas()) +
                                                " in the record at byte " + std::to_string(message.offset) +
                                                " is skipped: " + e.what()});
    }
  }
  const auto& channels = mcap_.channels();
  const bool any_frames = std::any_of(channels.begin(), channels.end(), [&](const auto& c) {
    return frame_schema(c.second, mcap_.schemas()).has_value();
  });
  if (!delivered_ && !channels.empty() && !any_frames) {
    std::string list;
    for (const auto& [id, channel] : channels)
      list += (list.empty() ? "" : ", ") + describe_channel(channel, mcap_.schemas());
    report_frame_problem({0,
                          mcap_.name() + " has no frame channel divcam reads (foxglove.RawImage or "
                                         "foxglove.CompressedImage with protobuf encoding, sensor_msgs/msg/Image "
                                         "or CompressedImage with cdr encoding, or divcam.RawFrame): " +
                              list,
                          ReadProblem::Kind::unsupported});
  }
  return false;
}

std::vector<ReadProblem> RecordingReader::problems() const {
  auto all = mcap_.problems();
  all.insert(all.end(), frame_problems_.begin(), frame_problems_.end());
  return all;
}

}  // namespace divcam::record
