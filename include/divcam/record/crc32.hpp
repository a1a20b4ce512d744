// CRC-32 as MCAP uses it (ISO-HDLC: reflected polynomial 0xEDB88320, the checksum of
// zlib's crc32 and of PNG), computed slice-by-8 so that 1080p frames stay cheap.
#pragma once

#include <cstdint>
#include <span>

namespace divcam::record {

class Crc32 {
 public:
  void update(std::span<const std::uint8_t> bytes);
  std::uint32_t value() const { return ~state_; }

 private:
  std::uint32_t state_ = 0xFFFFFFFFu;
};

std::uint32_t crc32(std::span<const std::uint8_t> bytes);

}  // namespace divcam::record
