#include "divcam/record/recording_info.hpp"

#include <algorithm>
#include <set>
#include <sstream>

#include "divcam/core/error.hpp"
#include "divcam/record/recording.hpp"

namespace divcam::record {
namespace {

std::vector<std::string> split_formats(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream stream(text);
  for (std::string item; std::getline(stream, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

StreamInfo describe_channel(const McapReader& reader, const Channel& channel) {
  StreamInfo stream{channel.id, channel.topic, channel.message_encoding, "", "", 0};
  if (const auto schema = reader.schemas().find(channel.schema_id); schema != reader.schemas().end()) {
    stream.schema_name = schema->second.name;
    stream.schema_encoding = schema->second.encoding;
  }
  return stream;
}

void from_summary(McapReader& reader, RecordingInfo& info) {
  const Summary& summary = *reader.summary();
  const Statistics statistics = summary.statistics.value_or(Statistics{});
  for (const auto& [id, channel] : summary.channels) {
    auto stream = describe_channel(reader, channel);
    if (const auto count = statistics.channel_message_counts.find(id); count != statistics.channel_message_counts.end())
      stream.messages = count->second;
    if (frame_schema(channel, reader.schemas())) info.frames += stream.messages;
    info.streams.push_back(std::move(stream));
  }
  info.messages = statistics.message_count;
  info.start_ns = statistics.message_start_time;
  info.end_ns = statistics.message_end_time;
  for (const auto& index : summary.metadata_indexes)
    if (auto metadata = reader.read_metadata(index)) info.metadata.push_back(std::move(*metadata));
}

void from_scan(McapReader& reader, RecordingInfo& info) {
  std::map<std::uint16_t, std::uint64_t> counts;
  std::set<std::string> formats;
  MessageView message;
  while (reader.next(message)) {
    if (info.messages == 0) info.start_ns = info.end_ns = message.log_time;
    info.start_ns = std::min(info.start_ns, message.log_time);
    info.end_ns = std::max(info.end_ns, message.log_time);
    ++info.messages;
    ++counts[message.channel_id];
    const auto channel = reader.channels().find(message.channel_id);
    if (channel == reader.channels().end()) continue;
    const auto schema = frame_schema(channel->second, reader.schemas());
    if (!schema) continue;
    try {
      formats.insert(describe_format(decode_frame(*schema, message.data, channel->second).view));
      ++info.frames;
    } catch (const Error&) {  // an undecodable frame is not counted
    }
  }
  for (const auto& [id, channel] : reader.channels()) {
    auto stream = describe_channel(reader, channel);
    stream.messages = counts[id];
    info.streams.push_back(std::move(stream));
  }
  info.formats.assign(formats.begin(), formats.end());
  info.metadata = reader.scanned_metadata();
}

}  // namespace

RecordingInfo inspect_recording(const std::string& path) {
  McapReader reader(path);
  RecordingInfo info;
  info.path = path;
  info.file_bytes = reader.file_size();
  info.library = reader.header().library;
  info.from_summary = reader.summary().has_value() && reader.summary()->statistics.has_value();
  if (info.from_summary) {
    from_summary(reader, info);
    reader.check_framing();  // what replay, which scans, would skip
  } else {
    from_scan(reader, info);
  }
  // The writer's own account of the frame formats replaces any scanned guess.
  const auto frames = std::find_if(info.metadata.begin(), info.metadata.end(),
                                   [](const Metadata& m) { return m.name == kFramesMetadata; });
  if (frames != info.metadata.end() && frames->entries.contains("formats"))
    info.formats = split_formats(frames->entries.at("formats"));
  info.problems = reader.problems();
  return info;
}

}  // namespace divcam::record
