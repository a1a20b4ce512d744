// Decoding encoded images (files, MJPEG frames) with checks before and after OpenCV:
// the size the header declares against a pixel limit before any pixel is allocated, and
// a JPEG's end marker, so a truncated file is not decoded into a half-grey image
// silently. The one place where divcam turns encoded bytes from outside into pixels.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include <opencv2/core.hpp>

namespace divcam::image {

// The size an encoded image declares in its header (PNG's IHDR, JPEG's SOFn).
struct EncodedSize {
  const char* format = "";  // "PNG", "JPEG"
  std::uint32_t width = 0;
  std::uint32_t height = 0;
};

// The size a PNG or JPEG declares, read from its header without decoding; nullopt for
// other formats and for bytes whose header does not parse (the decoder then decides).
std::optional<EncodedSize> encoded_size(std::span<const std::uint8_t> bytes);

// The most pixels (width x height) an image may declare: DIVCAM_MAX_IMAGE_PIXELS from the
// environment when set to a positive whole number, else kDefaultMaxImagePixels.
constexpr std::uint64_t kDefaultMaxImagePixels = 50'000'000;  // an 8K frame is 33 Mpx
std::uint64_t max_image_pixels();

// Throws divcam::Error naming `what` when the bytes declare more than `max_pixels`
// pixels, or are a JPEG that does not end with EOI (FF D9; trailing zero padding
// allowed): "truncated".
void check_encoded_image(std::span<const std::uint8_t> bytes, const std::string& what,
                         std::uint64_t max_pixels = max_image_pixels());

// check_encoded_image, then cv::imdecode with `flags`. Throws divcam::Error naming `what`
// when the bytes are refused or do not decode.
cv::Mat decode_image(std::span<const std::uint8_t> bytes, int flags, const std::string& what);

// The file's bytes through decode_image; throws divcam::Error when it cannot be read.
cv::Mat read_image(const std::string& path, int flags);

}  // namespace divcam::image
