#include "divcam/record/mcap_reader.hpp"

#include <algorithm>
#include <cstdio>

#include "byte_source.hpp"
#include "chunk_compression.hpp"
#include "divcam/core/error.hpp"
#include "mcap_codec.hpp"

namespace divcam::record {
namespace {

std::string hex32(std::uint32_t v) {
  char text[11];
  std::snprintf(text, sizeof text, "0x%08X", v);
  return text;
}

std::string hex_bytes(std::span<const std::uint8_t> bytes) {
  std::string out;
  for (const auto b : bytes) {
    char text[4];
    std::snprintf(text, sizeof text, "%s%02X", out.empty() ? "" : " ", b);
    out += text;
  }
  return out;
}

std::string at(std::uint64_t offset) { return " at byte " + std::to_string(offset); }

// No record of a divcam recording comes near this (a 4K BGR frame is 25 MB); a larger
// length is a corrupt field, and trusting it would allocate gigabytes.
constexpr std::uint64_t kMaxRecordBytes = std::uint64_t{1} << 30;

}  // namespace

McapReader::McapReader(const std::string& path, ProblemHandler on_problem)
    : bytes_(open_file_bytes(path)), name_(path), on_problem_(std::move(on_problem)) {
  open();
}

McapReader::McapReader(std::vector<std::uint8_t> bytes, std::string name, ProblemHandler on_problem)
    : bytes_(memory_bytes(std::move(bytes))), name_(std::move(name)), on_problem_(std::move(on_problem)) {
  open();
}

McapReader::~McapReader() = default;
McapReader::McapReader(McapReader&&) noexcept = default;
McapReader& McapReader::operator=(McapReader&&) noexcept = default;

std::uint64_t McapReader::file_size() const { return bytes_->size(); }

void McapReader::report(std::uint64_t offset, std::string message, ReadProblem::Kind kind) {
  // A looping replay meets the same damage on every pass: report it once.
  for (const auto& p : problems_)
    if (p.offset == offset && p.message == message) return;
  problems_.push_back({offset, std::move(message), kind});
  if (on_problem_) on_problem_(problems_.back());
}

void McapReader::open() {
  const std::uint64_t size = bytes_->size();
  const std::string expected = "an MCAP file starts with the magic " + hex_bytes(kMcapMagic);
  std::array<std::uint8_t, 8> magic{};
  if (size < magic.size())
    throw Error(name_ + " is not an MCAP file: it has only " + std::to_string(size) + " bytes; " + expected);
  bytes_->read(0, magic);
  if (!std::equal(magic.begin(), magic.begin() + 5, kMcapMagic.begin()) || magic[6] != '\r' || magic[7] != '\n')
    throw Error(name_ + " is not an MCAP file: it starts with " + hex_bytes(magic) + "; " + expected);
  if (magic[5] != kMcapMagic[5])
    throw Error(name_ + " is MCAP major version '" + std::string(1, static_cast<char>(magic[5])) +
                "'; divcam reads version '0'");
  data_crc_.update(magic);
  position_ = magic.size();

  // The Header must follow the magic; anything else is not an MCAP file.
  std::array<std::uint8_t, codec::kRecordPrefixBytes> prefix{};
  const std::string invalid = name_ + " is not a valid MCAP file: ";
  if (size < magic.size() + prefix.size()) throw Error(invalid + "it ends right after the magic");
  bytes_->read(magic.size(), prefix);
  if (prefix[0] != static_cast<std::uint8_t>(Opcode::header))
    throw Error(invalid + "the first record is " + opcode_name(prefix[0]) + ", expected a Header record");
  const std::uint64_t length = wire::load_le64(prefix.data() + 1);
  const std::uint64_t after = size - magic.size() - prefix.size();
  if (length > after)
    throw Error(invalid + "its Header record claims " + std::to_string(length) + " bytes but only " +
                std::to_string(after) + " follow");
  record_.resize(static_cast<std::size_t>(length));
  bytes_->read(magic.size() + prefix.size(), record_);
  try {
    wire::Decoder d(record_, "Header");
    header_ = codec::decode_header(d);
  } catch (const wire::Malformed& e) {
    throw Error(invalid + "its Header record is malformed (" + e.what() + ")");
  }
  data_crc_.update(prefix);
  data_crc_.update(record_);
  position_ = magic.size() + prefix.size() + length;
  data_start_ = position_;
  header_crc_ = data_crc_;

  read_summary();
  if (summary_) {
    schemas_ = summary_->schemas;
    channels_ = summary_->channels;
  }
}

void McapReader::read_summary() {
  const std::uint64_t size = bytes_->size();
  if (size < data_start_ + codec::kFooterRecordBytes + kMcapMagic.size()) return;
  std::array<std::uint8_t, 8> magic{};
  bytes_->read(size - magic.size(), magic);
  if (magic != kMcapMagic) return;  // no footer: the scan reports where the file stops

  const std::uint64_t footer_offset = size - magic.size() - codec::kFooterRecordBytes;
  std::vector<std::uint8_t> footer_bytes(codec::kFooterRecordBytes);
  bytes_->read(footer_offset, footer_bytes);
  wire::Decoder fd(footer_bytes, "Footer");
  const auto opcode = fd.u8();
  const auto length = fd.u64();
  if (opcode != static_cast<std::uint8_t>(Opcode::footer) || length != 20) {
    report(footer_offset, "the file ends with the MCAP magic but no Footer record precedes it; "
                          "its summary is not used and the data section is scanned instead");
    return;
  }
  const auto footer = codec::decode_footer(fd);
  if (footer.summary_start == 0) return;  // written without a summary
  if (footer.summary_start < data_start_ || footer.summary_start > footer_offset) {
    report(footer_offset, "the Footer points to a summary" + at(footer.summary_start) +
                              ", outside the file's summary area; the summary is not used");
    return;
  }
  // The summary CRC covers the summary, the summary offsets and the footer up to the CRC.
  std::vector<std::uint8_t> region(footer_offset + codec::kRecordPrefixBytes + 16 - footer.summary_start);
  bytes_->read(footer.summary_start, region);
  if (footer.summary_crc != 0 && crc32(region) != footer.summary_crc) {
    report(footer.summary_start, "the summary section failed its CRC check (stored " + hex32(footer.summary_crc) +
                                     ", computed " + hex32(crc32(region)) +
                                     "); it is not used and the data section is scanned instead");
    return;
  }
  std::uint64_t summary_end = footer_offset;
  if (footer.summary_offset_start >= footer.summary_start && footer.summary_offset_start <= footer_offset)
    summary_end = footer.summary_offset_start;

  Summary summary;
  std::span<const std::uint8_t> records(region.data(), summary_end - footer.summary_start);
  std::uint64_t offset = footer.summary_start;
  try {
    while (!records.empty()) {
      wire::Decoder prefix(records, "summary record");
      const auto op = prefix.u8();
      const auto content_size = prefix.u64();
      wire::Decoder d(prefix.raw(content_size), opcode_name(op));
      switch (static_cast<Opcode>(op)) {
        case Opcode::schema: {
          auto schema = codec::decode_schema(d);
          if (schema.id != 0) summary.schemas[schema.id] = std::move(schema);
          break;
        }
        case Opcode::channel: {
          auto channel = codec::decode_channel(d);
          summary.channels[channel.id] = std::move(channel);
          break;
        }
        case Opcode::statistics: summary.statistics = codec::decode_statistics(d); break;
        case Opcode::chunk_index: summary.chunk_indexes.push_back(codec::decode_chunk_index(d)); break;
        case Opcode::metadata_index: summary.metadata_indexes.push_back(codec::decode_metadata_index(d)); break;
        default: break;  // attachment indexes and later additions
      }
      const auto used = codec::kRecordPrefixBytes + static_cast<std::size_t>(content_size);
      records = records.subspan(used);
      offset += used;
    }
  } catch (const wire::Malformed& e) {
    report(offset, std::string("a summary record is malformed (") + e.what() +
                       "); the summary is not used and the data section is scanned instead");
    return;
  }
  summary_ = std::move(summary);
  for (const auto& index : summary_->chunk_indexes)
    if (index.chunk_start_offset >= data_start_ && index.chunk_start_offset < footer_offset)
      chunk_starts_.push_back(index.chunk_start_offset);
  std::sort(chunk_starts_.begin(), chunk_starts_.end());
  chunk_starts_.erase(std::unique(chunk_starts_.begin(), chunk_starts_.end()), chunk_starts_.end());
}

std::optional<Metadata> McapReader::read_metadata(const MetadataIndex& index) {
  const std::uint64_t size = bytes_->size();
  if (index.length < codec::kRecordPrefixBytes || index.offset > size || index.length > size - index.offset) {
    report(index.offset, "the Metadata Index for '" + index.name + "' points outside the file");
    return std::nullopt;
  }
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(index.length));
  bytes_->read(index.offset, bytes);
  try {
    wire::Decoder d(bytes, "Metadata");
    if (d.u8() != static_cast<std::uint8_t>(Opcode::metadata)) throw wire::Malformed("not a Metadata record");
    wire::Decoder content(d.raw(d.u64()), "Metadata");
    return codec::decode_metadata(content);
  } catch (const wire::Malformed& e) {
    report(index.offset, "the Metadata Index for '" + index.name + "' does not point to a valid Metadata record (" +
                             e.what() + ")");
    return std::nullopt;
  }
}

void McapReader::rewind() {
  position_ = data_start_;
  data_crc_ = header_crc_;
  finished_ = false;
  deferred_problem_.reset();
  data_crc_valid_ = true;
  chunk_records_ = {};
  chunk_position_ = 0;
}

std::optional<std::uint64_t> McapReader::resync_point(std::uint64_t offset, std::uint64_t length) const {
  const auto next = std::upper_bound(chunk_starts_.begin(), chunk_starts_.end(), offset);
  if (next == chunk_starts_.end()) return std::nullopt;
  const std::uint64_t available = bytes_->size() - offset - codec::kRecordPrefixBytes;
  const std::uint64_t before_next = *next - offset;
  if (length > kMaxRecordBytes || length > available || before_next < codec::kRecordPrefixBytes ||
      length > before_next - codec::kRecordPrefixBytes)
    return *next;
  return std::nullopt;
}

std::string McapReader::resync_message(std::uint8_t opcode, std::uint64_t offset, std::uint64_t length,
                                       std::uint64_t next) const {
  return opcode_name(opcode) + " record" + at(offset) + " claims " + std::to_string(length) +
         " bytes, running past the chunk the summary indexes" + at(next) + ": the length is corrupt; the " +
         std::to_string(next - offset) + " bytes from " + std::to_string(offset) +
         " are skipped and reading resumes at that chunk";
}

void McapReader::check_framing() {
  const std::uint64_t size = bytes_->size();
  std::uint64_t offset = data_start_;
  std::array<std::uint8_t, codec::kRecordPrefixBytes> prefix{};
  while (size - offset >= prefix.size()) {
    bytes_->read(offset, prefix);
    const std::uint8_t opcode = prefix[0];
    if (opcode == static_cast<std::uint8_t>(Opcode::data_end) || opcode == static_cast<std::uint8_t>(Opcode::footer))
      return;
    const std::uint64_t length = wire::load_le64(prefix.data() + 1);
    if (const auto next = resync_point(offset, length)) {
      report(offset, resync_message(opcode, offset, length, *next));
      offset = *next;
      continue;
    }
    if (length > kMaxRecordBytes || length > size - offset - prefix.size()) {
      report(offset, opcode_name(opcode) + " record" + at(offset) + " claims " + std::to_string(length) +
                         " bytes but the file ends after " + std::to_string(size - offset - prefix.size()) +
                         ": the length is corrupt; a scan stops here");
      return;
    }
    offset += prefix.size() + length;
  }
}

bool McapReader::read_record(std::uint8_t& opcode) {
  for (;;) {
    const std::uint64_t size = bytes_->size();
    const std::uint64_t remaining = size - position_;
    record_offset_ = position_;
    chunk_truncated_ = false;
    if (remaining == 0) {
      report(position_, "the file ends" + at(position_) +
                            " without a Data End record: it is truncated; every complete message before it was read",
             ReadProblem::Kind::truncated);
      return false;
    }
    std::array<std::uint8_t, codec::kRecordPrefixBytes> prefix{};
    if (remaining < prefix.size()) {
      report(position_, "the file ends inside a record header" + at(position_) +
                            ": it is truncated; every complete message before it was read",
             ReadProblem::Kind::truncated);
      return false;
    }
    bytes_->read(position_, prefix);
    opcode = prefix[0];
    const std::uint64_t length = wire::load_le64(prefix.data() + 1);
    const std::uint64_t available = remaining - prefix.size();
    // A length that runs into a chunk the summary indexes is corrupt: resume at that chunk
    // instead of losing everything after it. The data section's CRC no longer applies.
    if (const auto next = resync_point(position_, length)) {
      report(position_, resync_message(opcode, position_, length, *next));
      position_ = *next;
      data_crc_valid_ = false;
      continue;
    }
    if (length > kMaxRecordBytes) {
      report(position_, opcode_name(opcode) + " record" + at(position_) + " claims " + std::to_string(length) +
                            " bytes, more than the " + std::to_string(kMaxRecordBytes) +
                            " divcam accepts: the length is corrupt; reading stops here");
      return false;
    }
    if (length > available) {
      const std::string what = opcode_name(opcode) + " record" + at(position_) + " claims " + std::to_string(length) +
                               " bytes but the file ends after " + std::to_string(available);
      if (opcode != static_cast<std::uint8_t>(Opcode::chunk)) {
        report(position_, what + ": the file is truncated (or the length is corrupt); reading stops here",
               ReadProblem::Kind::truncated);
        return false;
      }
      // A chunk cut off by the end of the file: its complete records are still usable;
      // the truncation is reported after them, when the scan ends.
      deferred_problem_ = ReadProblem{position_, what + ": the file is truncated; the complete messages of "
                                                        "this chunk were read without a CRC check",
                                      ReadProblem::Kind::truncated};
      chunk_truncated_ = true;
      record_.resize(static_cast<std::size_t>(available));
      bytes_->read(position_ + prefix.size(), record_);
      position_ = size;
      finished_ = true;
      return true;
    }
    record_.resize(static_cast<std::size_t>(length));
    bytes_->read(position_ + prefix.size(), record_);
    crc_before_record_ = data_crc_;
    data_crc_.update(prefix);
    data_crc_.update(record_);
    position_ += prefix.size() + length;
    return true;
  }
}

void McapReader::handle_definition(std::uint8_t opcode, std::span<const std::uint8_t> content) {
  wire::Decoder d(content, opcode_name(opcode));
  if (opcode == static_cast<std::uint8_t>(Opcode::schema)) {
    auto schema = codec::decode_schema(d);
    if (schema.id != 0) schemas_[schema.id] = std::move(schema);  // id 0 is invalid: ignored (spec)
  } else {
    auto channel = codec::decode_channel(d);
    channels_[channel.id] = std::move(channel);
  }
}

void McapReader::enter_chunk() {
  wire::Decoder d(record_, "Chunk");
  const auto header = codec::decode_chunk_header(d);
  const auto stored = chunk_truncated_ ? d.raw(std::min<std::uint64_t>(header.records_size, d.remaining()))
                                       : d.raw(header.records_size);
  const std::string where = "Chunk" + at(record_offset_);
  std::span<const std::uint8_t> records = stored;
  if (!header.compression.empty()) {
    if (!is_supported_compression(header.compression)) {
      report(record_offset_, where + " is compressed with '" + header.compression +
                                 "', which divcam does not decompress (it reads zstd, lz4 and uncompressed "
                                 "chunks); its messages are skipped",
             ReadProblem::Kind::unsupported);
      return;
    }
    if (chunk_truncated_) return;  // a cut-off compressed chunk has no complete records; reported at the end
    if (header.uncompressed_size > kMaxRecordBytes)
      throw wire::Malformed("compressed chunk claims an uncompressed size of " +
                            std::to_string(header.uncompressed_size) + " bytes, more than the " +
                            std::to_string(kMaxRecordBytes) + " divcam accepts");
    decompress_chunk(header.compression, stored, header.uncompressed_size, decompressed_);
    records = decompressed_;
  } else if (header.uncompressed_size != header.records_size) {
    throw wire::Malformed("uncompressed chunk of " + std::to_string(header.records_size) +
                          " bytes claims an uncompressed size of " + std::to_string(header.uncompressed_size));
  }
  if (!chunk_truncated_ && header.uncompressed_crc != 0) {
    const auto crc = crc32(records);
    if (crc != header.uncompressed_crc) {
      report(record_offset_, where + " failed its CRC check (stored " + hex32(header.uncompressed_crc) +
                                 ", computed " + hex32(crc) + "): its " + std::to_string(records.size()) +
                                 " bytes of records are skipped");
      return;
    }
  }
  chunk_records_ = records;
  chunk_position_ = 0;
  chunk_offset_ = record_offset_;
}

bool McapReader::next_in_chunk(MessageView& out) {
  while (chunk_position_ < chunk_records_.size()) {
    const auto rest = chunk_records_.subspan(chunk_position_);
    const std::uint64_t inner = chunk_position_;
    if (rest.size() < codec::kRecordPrefixBytes ||
        wire::load_le64(rest.data() + 1) > rest.size() - codec::kRecordPrefixBytes) {
      if (!chunk_truncated_)
        report(chunk_offset_, "Chunk" + at(chunk_offset_) + ": the record at chunk offset " + std::to_string(inner) +
                                  " overruns the chunk; the rest of the chunk is skipped");
      break;
    }
    const std::uint8_t opcode = rest[0];
    const auto content = rest.subspan(codec::kRecordPrefixBytes,
                                      static_cast<std::size_t>(wire::load_le64(rest.data() + 1)));
    chunk_position_ += codec::kRecordPrefixBytes + content.size();
    try {
      switch (static_cast<Opcode>(opcode)) {
        case Opcode::message: {
          wire::Decoder d(content, "Message");
          out = codec::decode_message_header(d);
          out.data = d.rest();
          out.offset = chunk_offset_;
          return true;
        }
        case Opcode::schema:
        case Opcode::channel: handle_definition(opcode, content); break;
        default: break;
      }
    } catch (const wire::Malformed& e) {
      report(chunk_offset_, "Chunk" + at(chunk_offset_) + ": the " + opcode_name(opcode) + " record at chunk offset " +
                                std::to_string(inner) + " is malformed (" + e.what() + "); skipped");
    }
  }
  chunk_records_ = {};
  chunk_position_ = 0;
  return false;
}

bool McapReader::next(MessageView& out) {
  for (;;) {
    if (!chunk_records_.empty() && next_in_chunk(out)) return true;
    if (finished_) {
      if (deferred_problem_)
        report(deferred_problem_->offset, std::move(deferred_problem_->message), deferred_problem_->kind);
      deferred_problem_.reset();
      return false;
    }
    std::uint8_t opcode = 0;
    if (!read_record(opcode)) {
      finished_ = true;
      return false;
    }
    try {
      switch (static_cast<Opcode>(opcode)) {
        case Opcode::message: {
          wire::Decoder d(record_, "Message");
          out = codec::decode_message_header(d);
          out.data = d.rest();
          out.offset = record_offset_;
          return true;
        }
        case Opcode::chunk: enter_chunk(); break;
        case Opcode::schema:
        case Opcode::channel: handle_definition(opcode, record_); break;
        case Opcode::metadata: {
          wire::Decoder d(record_, "Metadata");
          scanned_metadata_.push_back(codec::decode_metadata(d));
          break;
        }
        case Opcode::data_end: {
          wire::Decoder d(record_, "Data End");
          const auto stored = d.u32();
          if (stored != 0 && data_crc_valid_ && stored != crc_before_record_.value())
            report(record_offset_, "the data section failed its CRC check (stored " + hex32(stored) + ", computed " +
                                       hex32(crc_before_record_.value()) + "): some bytes before" +
                                       at(record_offset_) + " were changed");
          reached_data_end_ = true;
          finished_ = true;
          return false;
        }
        case Opcode::footer:  // a writer that omitted Data End
          reached_data_end_ = true;
          finished_ = true;
          return false;
        default: break;  // Message Index, Attachment, opcodes of later spec versions
      }
    } catch (const wire::Malformed& e) {
      report(record_offset_, opcode_name(opcode) + " record" + at(record_offset_) + " is malformed (" + e.what() +
                                 "); skipped");
    }
  }
}

}  // namespace divcam::record
