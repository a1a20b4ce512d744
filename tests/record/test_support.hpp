// Shared by the record tests: scratch files, random frames, file bytes.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "divcam/core/error.hpp"
#include "divcam/image/frame.hpp"

namespace divcam::record::test {

// A fresh directory under the build tree for the running test, removed first.
inline std::filesystem::path scratch_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const auto dir = std::filesystem::path(DIVCAM_BINARY_DIR) / "test-scratch" / "record" /
                   (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::vector<std::uint8_t> read_bytes(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>()};
}

inline void write_bytes(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream file(path, std::ios::binary);
  file.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// An uncompressed frame of random bytes with `padding` bytes of stride beyond the minimum.
inline image::Frame random_frame(std::mt19937& rng, image::PixelFormat format, int width, int height,
                                 std::size_t padding, std::uint64_t sequence, std::int64_t timestamp_ns) {
  const std::size_t stride = image::min_stride(format, width) + padding;
  std::vector<std::uint8_t> bytes(image::frame_bytes(format, width, height, stride));
  std::uniform_int_distribution<int> byte(0, 255);
  for (auto& b : bytes) b = static_cast<std::uint8_t>(byte(rng));
  image::Frame frame;
  frame.assign(format, width, height, stride, bytes);
  frame.info = {timestamp_ns, sequence};
  return frame;
}

inline bool same_frame(const image::Frame& a, const image::Frame& b) {
  const auto va = a.view(), vb = b.view();
  return va.format == vb.format && va.width == vb.width && va.height == vb.height && va.stride == vb.stride &&
         a.info.timestamp_ns == b.info.timestamp_ns && a.info.sequence == b.info.sequence &&
         std::equal(va.data.begin(), va.data.end(), vb.data.begin(), vb.data.end());
}

}  // namespace divcam::record::test
