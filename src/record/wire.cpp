#include "wire.hpp"

namespace divcam::record::wire {

void Encoder::string(std::string_view s) {
  u32(static_cast<std::uint32_t>(s.size()));
  out_.insert(out_.end(), s.begin(), s.end());
}

std::size_t Encoder::begin_u32_length() {
  const std::size_t mark = out_.size();
  u32(0);
  return mark;
}

void Encoder::end_u32_length(std::size_t mark) { patch(mark, out_.size() - mark - 4, 4); }

std::size_t Encoder::begin_record(std::uint8_t opcode) {
  u8(opcode);
  const std::size_t mark = out_.size();
  u64(0);
  return mark;
}

void Encoder::end_record(std::size_t mark) { patch(mark, out_.size() - mark - 8, 8); }

std::span<const std::uint8_t> Decoder::raw(std::uint64_t n) {
  if (n > remaining())
    throw Malformed(std::string(what_) + ": a field needs " + std::to_string(n) + " bytes at byte " +
                    std::to_string(pos_) + " but only " + std::to_string(remaining()) + " remain");
  const auto out = bytes_.subspan(pos_, static_cast<std::size_t>(n));
  pos_ += static_cast<std::size_t>(n);
  return out;
}

std::string Decoder::string() {
  const auto bytes = raw(u32());
  return {bytes.begin(), bytes.end()};
}

std::uint64_t Decoder::le(int bytes) {
  const auto b = raw(static_cast<std::uint64_t>(bytes));
  std::uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | b[static_cast<std::size_t>(i)];
  return v;
}

}  // namespace divcam::record::wire
