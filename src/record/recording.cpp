#include "divcam/record/recording.hpp"

#include <algorithm>
#include <string>

#include "divcam/core/error.hpp"
#include "divcam/record/frame_message.hpp"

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

}  // namespace

std::string describe_format(const image::FrameView& frame) {
  return std::string(image::name(frame.format)) + " " + std::to_string(frame.width) + "x" +
         std::to_string(frame.height);
}

RecordingWriter::RecordingWriter(const std::string& path, RecordingOptions options)
    : mcap_(path, std::move(options.mcap)) {
  const auto schema = mcap_.add_schema(std::string(kFrameSchemaName), std::string(kFrameEncoding),
                                       as_bytes(frame_schema_text()));
  frame_channel_ = mcap_.add_channel(options.frame_topic, std::string(kFrameEncoding), schema);
}

void RecordingWriter::write_frame(const image::FrameView& frame, const image::FrameInfo& info) {
  if (info.timestamp_ns < 0)
    throw Error("cannot record a frame with the negative timestamp " + std::to_string(info.timestamp_ns) + " ns");
  if (frames_ > 0 && info.sequence > last_sequence_ + 1) sequence_gaps_ += info.sequence - last_sequence_ - 1;
  last_sequence_ = info.sequence;
  const auto header = encode_frame_header(frame, info);
  const std::span<const std::uint8_t> parts[] = {header, frame.data};
  const auto time = static_cast<std::uint64_t>(info.timestamp_ns);
  // MCAP's sequence is 32 bits; the frame header keeps all 64.
  mcap_.write_message(frame_channel_, static_cast<std::uint32_t>(info.sequence), time, time, parts);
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

void RecordingWriter::close() {
  mcap_.write_metadata({std::string(kFramesMetadata),
                        {{"formats", join(formats_)}, {"sequence_gaps", std::to_string(sequence_gaps_)}}});
  mcap_.close();
}

RecordingReader::RecordingReader(const std::string& path, ProblemHandler on_problem)
    : mcap_(path, on_problem), on_problem_(std::move(on_problem)) {}

RecordingReader::RecordingReader(std::vector<std::uint8_t> bytes, std::string name, ProblemHandler on_problem)
    : mcap_(std::move(bytes), std::move(name), on_problem), on_problem_(std::move(on_problem)) {}

bool RecordingReader::is_frame_channel(std::uint16_t channel) const {
  const auto it = mcap_.channels().find(channel);
  return it != mcap_.channels().end() && it->second.message_encoding == kFrameEncoding;
}

bool RecordingReader::next_frame(image::Frame& out) {
  MessageView message;
  while (mcap_.next(message)) {
    if (!is_frame_channel(message.channel_id)) continue;
    try {
      const auto frame = decode_frame_message(message.data);
      out.assign(frame.view.format, frame.view.width, frame.view.height, frame.view.stride, frame.view.data);
      out.info = frame.info;
      return true;
    } catch (const Error& e) {
      ReadProblem problem{message.offset, std::string("a frame message in the record at byte ") +
                                              std::to_string(message.offset) + " is skipped: " + e.what()};
      const bool known = std::any_of(frame_problems_.begin(), frame_problems_.end(), [&](const auto& p) {
        return p.offset == problem.offset && p.message == problem.message;
      });
      if (known) continue;  // met again on a later pass of a loop
      frame_problems_.push_back(std::move(problem));
      if (on_problem_) on_problem_(frame_problems_.back());
    }
  }
  return false;
}

std::vector<ReadProblem> RecordingReader::problems() const {
  auto all = mcap_.problems();
  all.insert(all.end(), frame_problems_.begin(), frame_problems_.end());
  return all;
}

}  // namespace divcam::record
