// Little-endian encoding and bounds-checked decoding of MCAP's primitive types
// (spec section "Serialization"): fixed-width integers, uint32-length strings, and
// uint32/uint64 length-prefixed byte ranges (arrays, maps, chunk records).
#pragma once

#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace divcam::record::wire {

// A field that does not fit in its record. Internal: the reader turns it into a problem
// report or a divcam::Error naming the record and its offset.
class Malformed : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Encoder {
 public:
  explicit Encoder(std::vector<std::uint8_t>& out) : out_(out) {}

  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v) { le(v, 2); }
  void u32(std::uint32_t v) { le(v, 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void raw(std::span<const std::uint8_t> bytes) { out_.insert(out_.end(), bytes.begin(), bytes.end()); }
  void string(std::string_view s);

  // A uint32 (resp. uint64) byte-length prefix for what is encoded until end_*(mark).
  std::size_t begin_u32_length();
  void end_u32_length(std::size_t mark);
  // A record: the opcode and a uint64 content length filled in by end_record(mark).
  std::size_t begin_record(std::uint8_t opcode);
  void end_record(std::size_t mark);

 private:
  void le(std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void patch(std::size_t at, std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out_[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
  }
  std::vector<std::uint8_t>& out_;
};

class Decoder {
 public:
  // `what` names the record in error messages (kept by value: callers pass temporaries).
  Decoder(std::span<const std::uint8_t> bytes, std::string_view what) : bytes_(bytes), what_(what) {}

  std::uint8_t u8() { return static_cast<std::uint8_t>(le(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(le(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  std::uint64_t u64() { return le(8); }
  std::span<const std::uint8_t> raw(std::uint64_t n);
  std::string string();
  // A sub-decoder over a uint32 (resp. uint64) length-prefixed range.
  Decoder u32_prefixed(std::string_view what) { return {raw(u32()), what}; }
  Decoder u64_prefixed(std::string_view what) { return {raw(u64()), what}; }
  std::span<const std::uint8_t> rest() { return raw(remaining()); }

  std::size_t remaining() const { return bytes_.size() - pos_; }
  std::size_t position() const { return pos_; }
  bool empty() const { return remaining() == 0; }

 private:
  std::uint64_t le(int bytes);
  std::span<const std::uint8_t> bytes_;
  std::string what_;
  std::size_t pos_ = 0;
};

inline std::uint64_t load_le64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

}  // namespace divcam::record::wire
