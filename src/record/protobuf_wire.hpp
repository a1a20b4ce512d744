// The protobuf wire format (protobuf.dev/programming-guides/encoding), as much of it as
// the Foxglove messages use: varints, fixed32 and length-delimited fields, packed doubles. Written
// by hand because a message is a few fields around one large byte string (the pixels),
// which the writer emits straight from the frame's buffer.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace divcam::record::protobuf {

enum WireType : std::uint8_t { varint = 0, fixed64 = 1, length_delimited = 2, fixed32 = 5 };

class Encoder {
 public:
  explicit Encoder(std::vector<std::uint8_t>& out) : out_(out) {}
  void tag(std::uint32_t field, WireType type) { raw_varint((std::uint64_t{field} << 3) | type); }
  void varint_field(std::uint32_t field, std::uint64_t value);
  void fixed32_field(std::uint32_t field, std::uint32_t value);
  void bytes_field(std::uint32_t field, std::span<const std::uint8_t> bytes);
  void string_field(std::uint32_t field, std::string_view text);
  // A repeated double, packed (proto3's default): the length, then 8 bytes each.
  void packed_doubles_field(std::uint32_t field, std::span<const double> values);
  // A google.protobuf.Timestamp (seconds 1, nanos 2) of `ns` >= 0.
  void timestamp_field(std::uint32_t field, std::int64_t ns);
  // The tag and length of a length-delimited field whose `length` bytes follow elsewhere.
  void length_prefix(std::uint32_t field, std::uint64_t length);
  void raw_varint(std::uint64_t value);

 private:
  std::vector<std::uint8_t>& out_;
};

struct Field {
  std::uint32_t number = 0;
  WireType type = varint;
  std::uint64_t value = 0;                 // varint, fixed32 and fixed64 fields
  std::span<const std::uint8_t> bytes;     // length-delimited fields
};

// Walks the fields of a message in wire order. Throws wire::Malformed on a varint longer
// than 10 bytes, a field running past the message, field number 0 or a wire type other
// than the four above (groups, deprecated since proto2, included).
class Decoder {
 public:
  explicit Decoder(std::span<const std::uint8_t> message) : bytes_(message) {}
  bool next(Field& out);

 private:
  std::uint64_t read_varint();
  std::span<const std::uint8_t> bytes_;
  std::size_t pos_ = 0;
};

}  // namespace divcam::record::protobuf
