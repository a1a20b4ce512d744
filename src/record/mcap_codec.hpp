// Encoding and decoding of the content of each MCAP record (the bytes after the opcode
// and the length), field by field in the order the spec lists them. Decoders throw
// wire::Malformed; fields a later spec version appends are ignored, as the spec asks.
#pragma once

#include "divcam/record/mcap_records.hpp"
#include "wire.hpp"

namespace divcam::record::codec {

// The fixed part of a Chunk record, before its records.
struct ChunkHeader {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;
  std::string compression;
  std::uint64_t records_size = 0;  // the uint64 length prefix of `records`
};

struct Footer {
  std::uint64_t summary_start = 0;
  std::uint64_t summary_offset_start = 0;
  std::uint32_t summary_crc = 0;
};

// Bytes of a Message record before its data: channel u16, sequence u32, two timestamps.
inline constexpr std::size_t kMessageHeaderBytes = 2 + 4 + 8 + 8;
// Bytes of the opcode and the uint64 length that precede every record's content.
inline constexpr std::size_t kRecordPrefixBytes = 1 + 8;
// A Footer record: prefix and three fields.
inline constexpr std::size_t kFooterRecordBytes = kRecordPrefixBytes + 8 + 8 + 4;

void encode(wire::Encoder& e, const Header& v);
void encode(wire::Encoder& e, const Schema& v);
void encode(wire::Encoder& e, const Channel& v);
void encode(wire::Encoder& e, const Metadata& v);
void encode(wire::Encoder& e, const Statistics& v);
void encode(wire::Encoder& e, const ChunkIndex& v);
void encode(wire::Encoder& e, const MetadataIndex& v);
void encode(wire::Encoder& e, const ChunkHeader& v);

Header decode_header(wire::Decoder& d);
Schema decode_schema(wire::Decoder& d);
Channel decode_channel(wire::Decoder& d);
Metadata decode_metadata(wire::Decoder& d);
Statistics decode_statistics(wire::Decoder& d);
ChunkIndex decode_chunk_index(wire::Decoder& d);
MetadataIndex decode_metadata_index(wire::Decoder& d);
ChunkHeader decode_chunk_header(wire::Decoder& d);
Footer decode_footer(wire::Decoder& d);
// The header fields of a Message; `d` is left at the data.
MessageView decode_message_header(wire::Decoder& d);

}  // namespace divcam::record::codec
