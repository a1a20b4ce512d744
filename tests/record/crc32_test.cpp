// CRC-32 (ISO-HDLC) against its published check value and a bit-by-bit reference.
#include "divcam/record/crc32.hpp"

#include <gtest/gtest.h>

#include <random>
#include <string_view>
#include <vector>

namespace divcam::record {
namespace {

// The definition: reflected polynomial 0xEDB88320, initial and final value 0xFFFFFFFF.
std::uint32_t bitwise_crc32(std::span<const std::uint8_t> bytes) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (const auto b : bytes) {
    c ^= b;
    for (int bit = 0; bit < 8; ++bit) c = (c & 1u) ? (c >> 1) ^ 0xEDB88320u : c >> 1;
  }
  return ~c;
}

TEST(Crc32, MatchesTheCatalogueCheckValue) {
  constexpr std::string_view text = "123456789";
  const std::span bytes(reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
  EXPECT_EQ(crc32(bytes), 0xCBF43926u);  // CRC-32/ISO-HDLC "check" in the CRC catalogue
  EXPECT_EQ(crc32({}), 0u);
}

TEST(Crc32, SliceBy8EqualsTheBitwiseDefinitionOnRandomBuffers) {
  std::mt19937 rng(20240611);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<std::size_t> length(0, 3000);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<std::uint8_t> data(length(rng));
    for (auto& b : data) b = static_cast<std::uint8_t>(byte(rng));
    ASSERT_EQ(crc32(data), bitwise_crc32(data)) << "length " << data.size();
  }
}

TEST(Crc32, IncrementalUpdatesEqualOneShot) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<std::uint8_t> data(5000);
  for (auto& b : data) b = static_cast<std::uint8_t>(byte(rng));
  for (int trial = 0; trial < 50; ++trial) {
    std::uniform_int_distribution<std::size_t> cut(0, data.size());
    std::size_t a = cut(rng), b = cut(rng);
    if (a > b) std::swap(a, b);
    Crc32 crc;
    const std::span all(data);
    crc.update(all.subspan(0, a));
    crc.update(all.subspan(a, b - a));
    crc.update(all.subspan(b));
    ASSERT_EQ(crc.value(), crc32(data));
  }
}

}  // namespace
}  // namespace divcam::record
