// Where a reader's bytes come from: a file read by offset (pread, so a reader never
// holds more of a large recording in memory than one record) or a memory buffer.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace divcam::record {

class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual std::uint64_t size() const = 0;
  // Reads exactly out.size() bytes at `offset`; the caller keeps within size().
  virtual void read(std::uint64_t offset, std::span<std::uint8_t> out) = 0;
};

// Throws divcam::Error naming the path when it cannot be opened.
std::unique_ptr<ByteSource> open_file_bytes(const std::string& path);
std::unique_ptr<ByteSource> memory_bytes(std::vector<std::uint8_t> bytes);

}  // namespace divcam::record
