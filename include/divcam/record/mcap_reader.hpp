// Reads MCAP files (https://mcap.dev/spec) written by divcam or any other writer.
//
// Two ways in: summary() is parsed from the end of the file at open (footer, summary
// section, summary CRC) and describes a complete file at once; next() scans the data
// section from the start in file order and yields every intact message, which also
// works for files without a summary (a recording cut off by a crash or a full disk).
//
// Chunks may be uncompressed or compressed with zstd or lz4. Damage is reported, never
// fatal once the file is known to be MCAP: a chunk whose CRC does not match (or whose
// compressed data does not decode) is skipped, a truncated file yields every complete message and then
// reports where it ends. Each report is a ReadProblem naming the byte offset; they are
// collected in problems() and passed to the handler as they are found. Input that is
// not MCAP at all (wrong magic, no Header record) throws divcam::Error.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "divcam/record/crc32.hpp"
#include "divcam/record/mcap_records.hpp"

namespace divcam::record {

struct ReadProblem {
  enum class Kind {
    corrupt,      // damaged bytes: a CRC mismatch or a malformed record; its data is skipped
    truncated,    // the file stops before its end; everything before was read
    unsupported,  // valid MCAP that divcam does not decode (a chunk compressed other than zstd or lz4)
  };
  std::uint64_t offset = 0;  // byte offset in the file where the damage was found
  std::string message;       // what was found there and what happens to the data
  Kind kind = Kind::corrupt;
};

using ProblemHandler = std::function<void(const ReadProblem&)>;

class ByteSource;  // a file or a memory buffer read by offset

class McapReader {
 public:
  // Opens a file; throws divcam::Error when it cannot be read or is not MCAP.
  explicit McapReader(const std::string& path, ProblemHandler on_problem = {});
  // Reads an in-memory file; `name` appears in messages.
  McapReader(std::vector<std::uint8_t> bytes, std::string name, ProblemHandler on_problem = {});
  ~McapReader();
  McapReader(McapReader&&) noexcept;
  McapReader& operator=(McapReader&&) noexcept;

  const std::string& name() const { return name_; }
  std::uint64_t file_size() const;
  const Header& header() const { return header_; }
  // The summary section, when the file has an intact one.
  const std::optional<Summary>& summary() const { return summary_; }
  // The Metadata record an index of the summary points to (nullopt and a problem if the
  // index points to something else).
  std::optional<Metadata> read_metadata(const MetadataIndex& index);

  // The next message of the data section in file order; false once the data section
  // has ended (Data End) or the file stops. `out.data` is valid until the next call.
  bool next(MessageView& out);
  // Starts the scan again from the first record after the header.
  void rewind();
  // True once a scan reached the Data End record (or the Footer) of a complete file.
  bool reached_data_end() const { return reached_data_end_; }

  // Schemas and channels known so far: those of the summary, then those the scan met.
  const std::map<std::uint16_t, Schema>& schemas() const { return schemas_; }
  const std::map<std::uint16_t, Channel>& channels() const { return channels_; }
  // Metadata records the scan met.
  const std::vector<Metadata>& scanned_metadata() const { return scanned_metadata_; }
  const std::vector<ReadProblem>& problems() const { return problems_; }

  // Walks the data section's record headers (not their contents, so it is quick on any
  // file) and reports what a scan would skip: a record whose length runs into a chunk
  // the summary indexes (a scan resumes at that chunk) or past the end of the file (a
  // scan stops there). For a file read from its summary, which a scan does not check.
  void check_framing();

 private:
  void open();
  void read_summary();
  bool read_record(std::uint8_t& opcode);
  void enter_chunk();
  bool next_in_chunk(MessageView& out);
  void handle_definition(std::uint8_t opcode, std::span<const std::uint8_t> content);
  void report(std::uint64_t offset, std::string message, ReadProblem::Kind kind = ReadProblem::Kind::corrupt);
  // The first chunk the summary indexes after `offset` when a record there of `length`
  // content bytes would run into it or past the file: the length is corrupt.
  std::optional<std::uint64_t> resync_point(std::uint64_t offset, std::uint64_t length) const;
  std::string resync_message(std::uint8_t opcode, std::uint64_t offset, std::uint64_t length,
                             std::uint64_t next) const;

  std::unique_ptr<ByteSource> bytes_;
  std::string name_;
  ProblemHandler on_problem_;
  Header header_;
  std::optional<Summary> summary_;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::vector<Metadata> scanned_metadata_;
  std::vector<ReadProblem> problems_;

  // Scan state.
  std::uint64_t data_start_ = 0;   // first record after the Header
  std::uint64_t position_ = 0;     // next top-level record
  std::uint64_t record_offset_ = 0;
  std::vector<std::uint8_t> record_;  // content of the current top-level record
  std::vector<std::uint8_t> decompressed_;  // records of the current compressed chunk
  Crc32 data_crc_;             // of every byte scanned so far (the Data End CRC)
  Crc32 header_crc_;           // of the magic and the Header, where a rewind restarts
  Crc32 crc_before_record_;    // data_crc_ before the current record
  bool data_crc_valid_ = true;  // false once a corrupt length made the scan skip bytes
  std::vector<std::uint64_t> chunk_starts_;  // the summary's chunk offsets, sorted
  bool finished_ = false;
  bool chunk_truncated_ = false;  // the current chunk is cut off by the end of the file
  std::optional<ReadProblem> deferred_problem_;  // reported once the scan ends
  bool reached_data_end_ = false;
  std::span<const std::uint8_t> chunk_records_;  // records of the open chunk
  std::size_t chunk_position_ = 0;
  std::uint64_t chunk_offset_ = 0;
};

}  // namespace divcam::record
