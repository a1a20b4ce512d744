#include "protobuf_wire.hpp"

#include <bit>
#include <string>

#include "wire.hpp"

namespace divcam::record::protobuf {

void Encoder::raw_varint(std::uint64_t value) {
  while (value >= 0x80) {
    out_.push_back(static_cast<std::uint8_t>(value | 0x80));
    value >>= 7;
  }
  out_.push_back(static_cast<std::uint8_t>(value));
}

void Encoder::varint_field(std::uint32_t field, std::uint64_t value) {
  tag(field, varint);
  raw_varint(value);
}

void Encoder::fixed32_field(std::uint32_t field, std::uint32_t value) {
  tag(field, fixed32);
  for (int i = 0; i < 4; ++i) out_.push_back(static_cast<std::uint8_t>(value >> (8 * i)));
}

void Encoder::length_prefix(std::uint32_t field, std::uint64_t length) {
  tag(field, length_delimited);
  raw_varint(length);
}

void Encoder::bytes_field(std::uint32_t field, std::span<const std::uint8_t> bytes) {
  length_prefix(field, bytes.size());
  out_.insert(out_.end(), bytes.begin(), bytes.end());
}

void Encoder::packed_doubles_field(std::uint32_t field, std::span<const double> values) {
  length_prefix(field, 8 * values.size());
  for (const double v : values) {
    const auto bits = std::bit_cast<std::uint64_t>(v);
    for (int i = 0; i < 8; ++i) out_.push_back(static_cast<std::uint8_t>(bits >> (8 * i)));
  }
}

void Encoder::timestamp_field(std::uint32_t field, std::int64_t ns) {
  constexpr std::int64_t kNsPerSecond = 1'000'000'000;
  std::vector<std::uint8_t> timestamp;
  Encoder t(timestamp);
  t.varint_field(1, static_cast<std::uint64_t>(ns / kNsPerSecond));
  t.varint_field(2, static_cast<std::uint64_t>(ns % kNsPerSecond));
  bytes_field(field, timestamp);
}

void Encoder::string_field(std::uint32_t field, std::string_view text) {
  bytes_field(field, {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
}

std::uint64_t Decoder::read_varint() {
  std::uint64_t value = 0;
  for (int shift = 0; shift < 70; shift += 7) {
    if (pos_ >= bytes_.size())
      throw wire::Malformed("a protobuf varint runs past the end of the message at byte " + std::to_string(pos_));
    const std::uint8_t byte = bytes_[pos_++];
    value |= static_cast<std::uint64_t>(byte & 0x7F) << shift;
    if ((byte & 0x80) == 0) return value;
  }
  throw wire::Malformed("a protobuf varint at byte " + std::to_string(pos_ - 10) + " is longer than 10 bytes");
}

bool Decoder::next(Field& out) {
  if (pos_ >= bytes_.size()) return false;
  const std::size_t start = pos_;
  const std::uint64_t key = read_varint();
  const std::uint64_t number = key >> 3;
  if (number == 0 || number > 0x1FFFFFFF)
    throw wire::Malformed("protobuf field number " + std::to_string(number) + " at byte " + std::to_string(start) +
                          " is invalid");
  out.number = static_cast<std::uint32_t>(number);
  const auto type = static_cast<std::uint8_t>(key & 7);
  const auto fixed = [&](std::size_t n) {
    if (bytes_.size() - pos_ < n)
      throw wire::Malformed("protobuf field " + std::to_string(number) + " at byte " + std::to_string(start) +
                            " runs past the end of the message");
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(bytes_[pos_ + i]) << (8 * i);
    pos_ += n;
    return v;
  };
  switch (type) {
    case varint: out.value = read_varint(); break;
    case fixed64: out.value = fixed(8); break;
    case fixed32: out.value = fixed(4); break;
    case length_delimited: {
      const std::uint64_t length = read_varint();
      if (length > bytes_.size() - pos_)
        throw wire::Malformed("protobuf field " + std::to_string(number) + " at byte " + std::to_string(start) +
                              " claims " + std::to_string(length) + " bytes but the message has " +
                              std::to_string(bytes_.size() - pos_) + " left");
      out.bytes = bytes_.subspan(pos_, static_cast<std::size_t>(length));
      pos_ += static_cast<std::size_t>(length);
      break;
    }
    default:
      throw wire::Malformed("protobuf field " + std::to_string(number) + " at byte " + std::to_string(start) +
                            " has wire type " + std::to_string(type) + ", which these messages do not use");
  }
  out.type = static_cast<WireType>(type);
  return true;
}

}  // namespace divcam::record::protobuf
