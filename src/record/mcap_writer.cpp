#include "divcam/record/mcap_writer.hpp"

#include <spdlog/spdlog.h>

#include <cerrno>
#include <cstring>

#include "divcam/core/error.hpp"
#include "mcap_codec.hpp"

namespace divcam::record {
namespace {

template <typename T>
std::vector<std::uint8_t> record_bytes(Opcode opcode, const T& content) {
  std::vector<std::uint8_t> out;
  wire::Encoder e(out);
  const auto mark = e.begin_record(static_cast<std::uint8_t>(opcode));
  codec::encode(e, content);
  e.end_record(mark);
  return out;
}

}  // namespace

McapWriter::McapWriter(const std::string& path, McapWriterOptions options)
    : path_(path), options_(std::move(options)) {
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) throw Error("cannot create " + path + ": " + std::strerror(errno));
  emit(kMcapMagic);
  emit_record(record_bytes(Opcode::header, Header{options_.profile, options_.library}));
}

McapWriter::~McapWriter() {
  if (file_ == nullptr) return;
  try {
    close();
  } catch (const std::exception& e) {
    spdlog::error("closing recording {}: {}", path_, e.what());
  }
}

void McapWriter::check_open() const {
  if (file_ == nullptr) throw Error("recording " + path_ + " is already closed");
}

void McapWriter::emit(std::span<const std::uint8_t> bytes) {
  if (bytes.empty()) return;
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size())
    throw Error("writing " + path_ + " failed at byte " + std::to_string(offset_) + ": " +
                std::strerror(errno));
  if (in_data_section_) data_crc_.update(bytes);
  offset_ += bytes.size();
}

std::uint16_t McapWriter::add_schema(std::string name, std::string encoding,
                                     std::span<const std::uint8_t> data) {
  check_open();
  Schema schema{static_cast<std::uint16_t>(schemas_.size() + 1), std::move(name), std::move(encoding),
                {data.begin(), data.end()}};
  // Outside chunks, so that a damaged chunk cannot take a schema or channel with it.
  emit_record(record_bytes(Opcode::schema, schema));
  schemas_.push_back(std::move(schema));
  return schemas_.back().id;
}

std::uint16_t McapWriter::add_channel(std::string topic, std::string message_encoding,
                                      std::uint16_t schema_id, StringMap metadata) {
  check_open();
  if (schema_id > schemas_.size())
    throw Error("channel " + topic + " refers to schema " + std::to_string(schema_id) +
                ", which was not added");
  Channel channel{static_cast<std::uint16_t>(channels_.size()), schema_id, std::move(topic),
                  std::move(message_encoding), std::move(metadata)};
  emit_record(record_bytes(Opcode::channel, channel));
  statistics_.channel_message_counts[channel.id] = 0;
  channels_.push_back(std::move(channel));
  return channels_.back().id;
}

void McapWriter::write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                               std::uint64_t publish_time,
                               std::span<const std::span<const std::uint8_t>> parts) {
  check_open();
  if (channel_id >= channels_.size())
    throw Error("message on channel " + std::to_string(channel_id) + ", which was not added");
  std::size_t data_size = 0;
  for (const auto& part : parts) data_size += part.size();
  if (chunk_index_.empty()) {
    chunk_start_time_ = log_time;
    chunk_end_time_ = log_time;
  }
  chunk_start_time_ = std::min(chunk_start_time_, log_time);
  chunk_end_time_ = std::max(chunk_end_time_, log_time);

  if (statistics_.message_count == 0) {
    statistics_.message_start_time = log_time;
    statistics_.message_end_time = log_time;
  }
  statistics_.message_start_time = std::min(statistics_.message_start_time, log_time);
  statistics_.message_end_time = std::max(statistics_.message_end_time, log_time);
  ++statistics_.message_count;
  ++statistics_.channel_message_counts[channel_id];

  std::vector<std::uint8_t> prefix;
  wire::Encoder e(prefix);
  e.u8(static_cast<std::uint8_t>(Opcode::message));
  e.u64(codec::kMessageHeaderBytes + data_size);
  e.u16(channel_id);
  e.u32(sequence);
  e.u64(log_time);
  e.u64(publish_time);

  if (chunk_index_.empty() && prefix.size() + data_size >= options_.chunk_size) {
    // A message that fills a chunk on its own (a large frame) is written straight from
    // the caller's buffers: no copy of the pixels into the chunk buffer.
    chunk_index_[channel_id].emplace_back(log_time, 0);
    std::vector<std::span<const std::uint8_t>> pieces{prefix};
    pieces.insert(pieces.end(), parts.begin(), parts.end());
    Crc32 crc;
    for (const auto& piece : pieces) crc.update(piece);
    emit_chunk(pieces, crc.value());
    return;
  }
  chunk_index_[channel_id].emplace_back(log_time, chunk_.size());
  chunk_.reserve(chunk_.size() + prefix.size() + data_size);
  chunk_.insert(chunk_.end(), prefix.begin(), prefix.end());
  for (const auto& part : parts) chunk_.insert(chunk_.end(), part.begin(), part.end());
  if (chunk_.size() >= options_.chunk_size) flush_chunk();
}

void McapWriter::write_metadata(const Metadata& metadata) {
  check_open();
  const auto record = record_bytes(Opcode::metadata, metadata);
  metadata_indexes_.push_back({offset_, record.size(), metadata.name});
  emit_record(record);
  ++statistics_.metadata_count;
}

void McapWriter::flush_chunk() {
  if (chunk_index_.empty()) return;
  const std::span<const std::uint8_t> records[] = {chunk_};
  emit_chunk(records, crc32(chunk_));
  chunk_.clear();
}

void McapWriter::emit_chunk(std::span<const std::span<const std::uint8_t>> records, std::uint32_t records_crc) {
  std::uint64_t records_size = 0;
  for (const auto& piece : records) records_size += piece.size();
  ChunkIndex index;
  index.message_start_time = chunk_start_time_;
  index.message_end_time = chunk_end_time_;
  index.chunk_start_offset = offset_;
  index.compressed_size = records_size;
  index.uncompressed_size = records_size;

  const codec::ChunkHeader header{chunk_start_time_, chunk_end_time_, records_size, records_crc, "", records_size};
  scratch_.clear();
  wire::Encoder e(scratch_);
  e.u8(static_cast<std::uint8_t>(Opcode::chunk));
  e.u64(0);
  const std::size_t content_start = scratch_.size();
  codec::encode(e, header);
  const std::uint64_t content_size = scratch_.size() - content_start + records_size;
  for (int i = 0; i < 8; ++i) scratch_[1 + i] = static_cast<std::uint8_t>(content_size >> (8 * i));
  emit(scratch_);
  for (const auto& piece : records) emit(piece);
  index.chunk_length = offset_ - index.chunk_start_offset;

  // One Message Index per channel, right after the chunk (spec: Message Index).
  const std::uint64_t indexes_start = offset_;
  for (const auto& [channel, entries] : chunk_index_) {
    scratch_.clear();
    wire::Encoder m(scratch_);
    const auto mark = m.begin_record(static_cast<std::uint8_t>(Opcode::message_index));
    m.u16(channel);
    const auto array = m.begin_u32_length();
    for (const auto& [time, offset] : entries) {
      m.u64(time);
      m.u64(offset);
    }
    m.end_u32_length(array);
    m.end_record(mark);
    index.message_index_offsets[channel] = offset_;
    emit(scratch_);
  }
  index.message_index_length = offset_ - indexes_start;
  chunk_indexes_.push_back(std::move(index));
  ++statistics_.chunk_count;
  chunk_index_.clear();
}

void McapWriter::close() {
  check_open();
  try {
    finish();
  } catch (...) {
    std::fclose(std::exchange(file_, nullptr));
    throw;
  }
  if (std::fclose(std::exchange(file_, nullptr)) != 0)
    throw Error("closing " + path_ + " failed: " + std::strerror(errno));
}

void McapWriter::finish() {
  flush_chunk();
  std::vector<std::uint8_t> data_end;
  {
    wire::Encoder e(data_end);
    const auto mark = e.begin_record(static_cast<std::uint8_t>(Opcode::data_end));
    e.u32(data_crc_.value());
    e.end_record(mark);
  }
  in_data_section_ = false;
  emit(data_end);

  // Summary: records grouped by opcode, each group located by a Summary Offset.
  const std::uint64_t summary_start = offset_;
  Crc32 summary_crc;
  std::vector<std::uint8_t> summary;
  std::vector<std::uint8_t> offsets;
  wire::Encoder offsets_encoder(offsets);
  const auto group = [&](Opcode opcode, const auto& items) {
    if (items.empty()) return;
    const std::uint64_t start = summary_start + summary.size();
    for (const auto& item : items) {
      const auto bytes = record_bytes(opcode, item);
      summary.insert(summary.end(), bytes.begin(), bytes.end());
    }
    const auto mark = offsets_encoder.begin_record(static_cast<std::uint8_t>(Opcode::summary_offset));
    offsets_encoder.u8(static_cast<std::uint8_t>(opcode));
    offsets_encoder.u64(start);
    offsets_encoder.u64(summary_start + summary.size() - start);
    offsets_encoder.end_record(mark);
  };
  statistics_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  statistics_.channel_count = static_cast<std::uint32_t>(channels_.size());
  group(Opcode::schema, schemas_);
  group(Opcode::channel, channels_);
  group(Opcode::statistics, std::vector<Statistics>{statistics_});
  group(Opcode::chunk_index, chunk_indexes_);
  group(Opcode::metadata_index, metadata_indexes_);
  const std::uint64_t summary_offset_start = summary_start + summary.size();

  std::vector<std::uint8_t> footer;
  wire::Encoder f(footer);
  f.u8(static_cast<std::uint8_t>(Opcode::footer));
  f.u64(8 + 8 + 4);
  f.u64(summary_start);
  f.u64(summary_offset_start);
  // The summary CRC covers the summary, the summary offsets and the footer up to this field.
  summary_crc.update(summary);
  summary_crc.update(offsets);
  summary_crc.update(footer);
  f.u32(summary_crc.value());

  emit(summary);
  emit(offsets);
  emit(footer);
  emit(kMcapMagic);
}

}  // namespace divcam::record
