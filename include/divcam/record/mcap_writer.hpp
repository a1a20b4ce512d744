// Writes MCAP files (https://mcap.dev/spec): messages are batched into uncompressed
// chunks with a CRC each and a Message Index per channel; closing writes Data End (with
// the CRC of the data section), a summary section (schemas, channels, statistics, chunk
// and metadata indexes), summary offsets and the footer, so readers can describe a file
// from its end without reading its data.
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "divcam/record/crc32.hpp"
#include "divcam/record/mcap_records.hpp"

namespace divcam::record {

struct McapWriterOptions {
  // A chunk is closed once its records reach this size; a message larger than that gets
  // a chunk of its own. Small chunks lose less to a damaged byte, large ones index less.
  std::size_t chunk_size = 1 << 20;
  std::string profile = "x-divcam";
  std::string library = std::string("divcam ") + DIVCAM_VERSION;
};

class McapWriter {
 public:
  // Creates (truncates) `path`; throws divcam::Error when it cannot.
  explicit McapWriter(const std::string& path, McapWriterOptions options = {});
  // Closes the file if close() was not called; errors are then only logged.
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  std::uint16_t add_schema(std::string name, std::string encoding, std::span<const std::uint8_t> data);
  std::uint16_t add_channel(std::string topic, std::string message_encoding, std::uint16_t schema_id,
                            StringMap metadata = {});

  // The message data is the concatenation of `parts` (a frame: its header, then its pixels).
  void write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                     std::uint64_t publish_time, std::span<const std::span<const std::uint8_t>> parts);
  void write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                     std::uint64_t publish_time, std::span<const std::uint8_t> data) {
    write_message(channel_id, sequence, log_time, publish_time, std::span(&data, 1));
  }
  void write_metadata(const Metadata& metadata);

  // Flushes the last chunk and writes the summary and footer; throws divcam::Error on an
  // I/O failure. Further writes are refused.
  void close();

  std::uint64_t bytes_written() const { return offset_; }

 private:
  void flush_chunk();
  // Writes a Chunk of `records` (their concatenation), its Message Indexes (chunk_index_)
  // and its Chunk Index entry.
  void emit_chunk(std::span<const std::span<const std::uint8_t>> records, std::uint32_t records_crc);
  void finish();
  void emit(std::span<const std::uint8_t> bytes);
  void emit_record(const std::vector<std::uint8_t>& record) { emit(record); }
  void check_open() const;

  std::string path_;
  McapWriterOptions options_;
  std::FILE* file_ = nullptr;
  std::uint64_t offset_ = 0;
  bool in_data_section_ = true;
  Crc32 data_crc_;

  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<MetadataIndex> metadata_indexes_;
  std::vector<ChunkIndex> chunk_indexes_;
  Statistics statistics_;

  // The open chunk: its records, time range and per-channel (log_time, offset) index.
  std::vector<std::uint8_t> chunk_;
  std::uint64_t chunk_start_time_ = 0;
  std::uint64_t chunk_end_time_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
  std::vector<std::uint8_t> scratch_;
};

}  // namespace divcam::record
