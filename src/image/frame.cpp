#include "divcam/image/frame.hpp"

#include <cstring>

#include "divcam/core/error.hpp"

namespace divcam::image {

void Frame::reset(PixelFormat format, int width, int height) {
  if (is_compressed(format)) throw Error("Frame::reset needs an uncompressed format");
  if (width <= 0 || height <= 0) throw Error("frame size must be positive");
  if (needs_even_width(format) && width % 2 != 0)
    throw Error(std::string(name(format)) + " needs an even width, got " + std::to_string(width));
  format_ = format;
  width_ = width;
  height_ = height;
  stride_ = min_stride(format, width);
  size_ = frame_bytes(format, width, height, stride_);
  if (bytes_.size() < size_) bytes_.resize(size_);
}

void Frame::assign(PixelFormat format, int width, int height, std::size_t stride,
                   std::span<const std::uint8_t> bytes) {
  format_ = format;
  width_ = width;
  height_ = height;
  stride_ = stride;
  size_ = bytes.size();
  if (bytes_.size() < size_) bytes_.resize(size_);
  if (size_ != 0) std::memcpy(bytes_.data(), bytes.data(), size_);
}

}  // namespace divcam::image
