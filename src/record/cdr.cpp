#include "cdr.hpp"

#include "wire.hpp"

namespace divcam::record::cdr {
namespace {

constexpr std::size_t kHeaderBytes = 4;

std::string hex16(unsigned v) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out = "0x";
  for (int shift = 12; shift >= 0; shift -= 4) out += kDigits[(v >> shift) & 15];
  return out;
}

}  // namespace

Encoder::Encoder(std::vector<std::uint8_t>& out) : out_(out) { out_.assign({0x00, 0x01, 0x00, 0x00}); }

void Encoder::align(std::size_t size) {
  while ((out_.size() - kHeaderBytes) % size != 0) out_.push_back(0);
}

void Encoder::u32(std::uint32_t v) {
  align(4);
  for (int i = 0; i < 4; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

void Encoder::string(std::string_view text) {
  u32(static_cast<std::uint32_t>(text.size() + 1));
  out_.insert(out_.end(), text.begin(), text.end());
  out_.push_back(0);
}

Decoder::Decoder(std::span<const std::uint8_t> message) {
  if (message.size() < kHeaderBytes)
    throw wire::Malformed("CDR message of " + std::to_string(message.size()) +
                          " bytes is shorter than its 4-byte encapsulation header");
  // The representation identifier, big-endian: CDR_BE 0, CDR_LE 1, CDR2_BE 6, CDR2_LE 7.
  const unsigned kind = (unsigned{message[0]} << 8) | message[1];
  if (kind != 0 && kind != 1 && kind != 6 && kind != 7)
    throw wire::Malformed("CDR encapsulation " + hex16(kind) +
                          " is not plain CDR (0x0000, 0x0001) or CDR2 (0x0006, 0x0007)");
  little_endian_ = (kind & 1) != 0;
  body_ = message.subspan(kHeaderBytes);
}

std::span<const std::uint8_t> Decoder::take(std::size_t n) {
  if (n > body_.size() - pos_)
    throw wire::Malformed("a field needs " + std::to_string(n) + " bytes at byte " +
                          std::to_string(kHeaderBytes + pos_) + " but only " + std::to_string(body_.size() - pos_) +
                          " remain (truncated?)");
  const auto out = body_.subspan(pos_, n);
  pos_ += n;
  return out;
}

void Decoder::align(std::size_t size) {
  // Padding past the end of the message is a truncation as well.
  take((size - pos_ % size) % size);
}

std::uint8_t Decoder::u8() { return take(1)[0]; }

std::uint32_t Decoder::u32() {
  align(4);
  const auto b = take(4);
  return little_endian_ ? std::uint32_t{b[0]} | std::uint32_t{b[1]} << 8 | std::uint32_t{b[2]} << 16 |
                              std::uint32_t{b[3]} << 24
                        : std::uint32_t{b[3]} | std::uint32_t{b[2]} << 8 | std::uint32_t{b[1]} << 16 |
                              std::uint32_t{b[0]} << 24;
}

std::string Decoder::string() {
  const auto bytes = take(u32());
  // The length counts the trailing NUL; a writer that leaves it out is read as well.
  const auto text = !bytes.empty() && bytes.back() == 0 ? bytes.first(bytes.size() - 1) : bytes;
  return {text.begin(), text.end()};
}

std::span<const std::uint8_t> Decoder::bytes() { return take(u32()); }

}  // namespace divcam::record::cdr
