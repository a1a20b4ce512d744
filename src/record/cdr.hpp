// OMG's Common Data Representation as ROS 2 messages use it on the wire (DDS-XTypes
// 1.3, sec. 7.4): a 4-byte encapsulation header, then the fields in declaration order,
// each primitive aligned to its own size relative to the end of that header. Only what
// sensor_msgs/msg/Image needs: 8- and 32-bit integers, strings (a uint32 length that
// counts a trailing NUL) and byte sequences (a uint32 count). Plain (final) types, so
// XCDR1's CDR and XCDR2's CDR2 lay them out alike for these types.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace divcam::record::cdr {

// Writes little-endian CDR (encapsulation CDR_LE: 00 01 00 00).
class Encoder {
 public:
  // Replaces the contents of `out` with the encapsulation header.
  explicit Encoder(std::vector<std::uint8_t>& out);
  void u8(std::uint8_t v) { out_.push_back(v); }
  void u32(std::uint32_t v);
  void string(std::string_view text);

 private:
  void align(std::size_t size);
  std::vector<std::uint8_t>& out_;
};

// Reads the fields of a CDR message after checking its encapsulation header (CDR or
// CDR2, either byte order). Throws wire::Malformed naming the byte at which a field runs
// past the message, and for another encapsulation (parameter lists, delimited CDR2).
class Decoder {
 public:
  explicit Decoder(std::span<const std::uint8_t> message);
  std::uint8_t u8();
  std::uint32_t u32();
  std::int32_t i32() { return static_cast<std::int32_t>(u32()); }
  std::string string();
  std::span<const std::uint8_t> bytes();  // a sequence<uint8>

 private:
  std::span<const std::uint8_t> take(std::size_t n);
  void align(std::size_t size);
  std::span<const std::uint8_t> body_;  // after the encapsulation header
  std::size_t pos_ = 0;
  bool little_endian_ = true;
};

}  // namespace divcam::record::cdr
