#include "mcap_codec.hpp"

namespace divcam::record::codec {
namespace {

void encode_string_map(wire::Encoder& e, const StringMap& map) {
  const auto mark = e.begin_u32_length();
  for (const auto& [key, value] : map) {
    e.string(key);
    e.string(value);
  }
  e.end_u32_length(mark);
}

void encode_u16_u64_map(wire::Encoder& e, const std::map<std::uint16_t, std::uint64_t>& map) {
  const auto mark = e.begin_u32_length();
  for (const auto& [key, value] : map) {
    e.u16(key);
    e.u64(value);
  }
  e.end_u32_length(mark);
}

StringMap decode_string_map(wire::Decoder& d) {
  auto entries = d.u32_prefixed("map<string, string>");
  StringMap map;
  while (!entries.empty()) {
    auto key = entries.string();
    map[std::move(key)] = entries.string();
  }
  return map;
}

std::map<std::uint16_t, std::uint64_t> decode_u16_u64_map(wire::Decoder& d) {
  auto entries = d.u32_prefixed("map<uint16, uint64>");
  std::map<std::uint16_t, std::uint64_t> map;
  while (!entries.empty()) {
    const auto key = entries.u16();
    map[key] = entries.u64();
  }
  return map;
}

}  // namespace

void encode(wire::Encoder& e, const Header& v) {
  e.string(v.profile);
  e.string(v.library);
}

void encode(wire::Encoder& e, const Schema& v) {
  e.u16(v.id);
  e.string(v.name);
  e.string(v.encoding);
  e.u32(static_cast<std::uint32_t>(v.data.size()));
  e.raw(v.data);
}

void encode(wire::Encoder& e, const Channel& v) {
  e.u16(v.id);
  e.u16(v.schema_id);
  e.string(v.topic);
  e.string(v.message_encoding);
  encode_string_map(e, v.metadata);
}

void encode(wire::Encoder& e, const Metadata& v) {
  e.string(v.name);
  encode_string_map(e, v.entries);
}

void encode(wire::Encoder& e, const Statistics& v) {
  e.u64(v.message_count);
  e.u16(v.schema_count);
  e.u32(v.channel_count);
  e.u32(v.attachment_count);
  e.u32(v.metadata_count);
  e.u32(v.chunk_count);
  e.u64(v.message_start_time);
  e.u64(v.message_end_time);
  encode_u16_u64_map(e, v.channel_message_counts);
}

void encode(wire::Encoder& e, const ChunkIndex& v) {
  e.u64(v.message_start_time);
  e.u64(v.message_end_time);
  e.u64(v.chunk_start_offset);
  e.u64(v.chunk_length);
  encode_u16_u64_map(e, v.message_index_offsets);
  e.u64(v.message_index_length);
  e.string(v.compression);
  e.u64(v.compressed_size);
  e.u64(v.uncompressed_size);
}

void encode(wire::Encoder& e, const MetadataIndex& v) {
  e.u64(v.offset);
  e.u64(v.length);
  e.string(v.name);
}

void encode(wire::Encoder& e, const ChunkHeader& v) {
  e.u64(v.message_start_time);
  e.u64(v.message_end_time);
  e.u64(v.uncompressed_size);
  e.u32(v.uncompressed_crc);
  e.string(v.compression);
  e.u64(v.records_size);
}

Header decode_header(wire::Decoder& d) {
  Header v;
  v.profile = d.string();
  v.library = d.string();
  return v;
}

Schema decode_schema(wire::Decoder& d) {
  Schema v;
  v.id = d.u16();
  v.name = d.string();
  v.encoding = d.string();
  const auto data = d.raw(d.u32());
  v.data.assign(data.begin(), data.end());
  return v;
}

Channel decode_channel(wire::Decoder& d) {
  Channel v;
  v.id = d.u16();
  v.schema_id = d.u16();
  v.topic = d.string();
  v.message_encoding = d.string();
  v.metadata = decode_string_map(d);
  return v;
}

Metadata decode_metadata(wire::Decoder& d) {
  Metadata v;
  v.name = d.string();
  v.entries = decode_string_map(d);
  return v;
}

Statistics decode_statistics(wire::Decoder& d) {
  Statistics v;
  v.message_count = d.u64();
  v.schema_count = d.u16();
  v.channel_count = d.u32();
  v.attachment_count = d.u32();
  v.metadata_count = d.u32();
  v.chunk_count = d.u32();
  v.message_start_time = d.u64();
  v.message_end_time = d.u64();
  v.channel_message_counts = decode_u16_u64_map(d);
  return v;
}

ChunkIndex decode_chunk_index(wire::Decoder& d) {
  ChunkIndex v;
  v.message_start_time = d.u64();
  v.message_end_time = d.u64();
  v.chunk_start_offset = d.u64();
  v.chunk_length = d.u64();
  v.message_index_offsets = decode_u16_u64_map(d);
  v.message_index_length = d.u64();
  v.compression = d.string();
  v.compressed_size = d.u64();
  v.uncompressed_size = d.u64();
  return v;
}

MetadataIndex decode_metadata_index(wire::Decoder& d) {
  MetadataIndex v;
  v.offset = d.u64();
  v.length = d.u64();
  v.name = d.string();
  return v;
}

ChunkHeader decode_chunk_header(wire::Decoder& d) {
  ChunkHeader v;
  v.message_start_time = d.u64();
  v.message_end_time = d.u64();
  v.uncompressed_size = d.u64();
  v.uncompressed_crc = d.u32();
  v.compression = d.string();
  v.records_size = d.u64();
  return v;
}

Footer decode_footer(wire::Decoder& d) {
  Footer v;
  v.summary_start = d.u64();
  v.summary_offset_start = d.u64();
  v.summary_crc = d.u32();
  return v;
}

MessageView decode_message_header(wire::Decoder& d) {
  MessageView v;
  v.channel_id = d.u16();
  v.sequence = d.u32();
  v.log_time = d.u64();
  v.publish_time = d.u64();
  return v;
}

}  // namespace divcam::record::codec

namespace divcam::record {

std::string opcode_name(std::uint8_t opcode) {
  static constexpr const char* kNames[] = {
      "Header",      "Footer",          "Schema",     "Channel",  "Message",
      "Chunk",       "Message Index",   "Chunk Index", "Attachment", "Attachment Index",
      "Statistics",  "Metadata",        "Metadata Index", "Summary Offset", "Data End"};
  if (opcode >= 0x01 && opcode <= 0x0F) return kNames[opcode - 1];
  static constexpr char kHex[] = "0123456789ABCDEF";
  return std::string("opcode 0x") + kHex[opcode >> 4] + kHex[opcode & 0xF];
}

}  // namespace divcam::record
