// Frames: a non-owning view of pixel memory with its stride (a V4L2 buffer, a
// shared-memory slot, a decoded image) and an owning frame that reuses its storage.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "divcam/image/pixel_format.hpp"

namespace divcam::image {

struct FrameView {
  PixelFormat format = PixelFormat::GREY;
  int width = 0;
  int height = 0;
  std::size_t stride = 0;          // bytes per row of plane 0
  std::span<const std::uint8_t> data;  // all planes, contiguous (MJPEG: the JPEG bytes)

  const std::uint8_t* row(int y) const { return data.data() + static_cast<std::size_t>(y) * stride; }
};

// Metadata a capture attaches to each frame.
struct FrameInfo {
  std::int64_t timestamp_ns = 0;  // capture time (CLOCK_MONOTONIC for live sources)
  std::uint64_t sequence = 0;     // the source's frame counter; gaps are drops
};

class Frame {
 public:
  Frame() = default;
  // Allocates (or reuses) storage for an uncompressed frame with minimal stride.
  void reset(PixelFormat format, int width, int height);
  // Sets the frame to a copy of `bytes` (storage is reused when large enough).
  void assign(PixelFormat format, int width, int height, std::size_t stride,
              std::span<const std::uint8_t> bytes);

  FrameView view() const { return {format_, width_, height_, stride_, {bytes_.data(), size_}}; }
  std::span<std::uint8_t> bytes() { return {bytes_.data(), size_}; }
  std::uint8_t* row(int y) { return bytes_.data() + static_cast<std::size_t>(y) * stride_; }

  PixelFormat format() const { return format_; }
  int width() const { return width_; }
  int height() const { return height_; }
  std::size_t stride() const { return stride_; }
  bool empty() const { return size_ == 0; }

  FrameInfo info;

 private:
  PixelFormat format_ = PixelFormat::GREY;
  int width_ = 0;
  int height_ = 0;
  std::size_t stride_ = 0;
  std::size_t size_ = 0;
  std::vector<std::uint8_t> bytes_;  // capacity only grows: no allocation per frame
};

}  // namespace divcam::image
