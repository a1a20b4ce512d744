#include "divcam/image/decode.hpp"

#include <charconv>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "divcam/core/error.hpp"

namespace divcam::image {
namespace {

std::uint32_t be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
}
std::uint32_t be16(const std::uint8_t* p) { return (std::uint32_t{p[0]} << 8) | p[1]; }

bool is_jpeg(std::span<const std::uint8_t> b) { return b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF; }

std::optional<EncodedSize> png_size(std::span<const std::uint8_t> b) {
  static constexpr std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  // signature, IHDR's length and type, then width and height (big-endian)
  if (b.size() < 24 || std::memcmp(b.data(), kSignature, 8) != 0 || std::memcmp(b.data() + 12, "IHDR", 4) != 0)
    return std::nullopt;
  return EncodedSize{"PNG", be32(b.data() + 16), be32(b.data() + 20)};
}

// The first start-of-frame segment's size, walking the marker segments before it.
std::optional<EncodedSize> jpeg_size(std::span<const std::uint8_t> b) {
  if (!is_jpeg(b)) return std::nullopt;
  std::size_t i = 2;
  while (i + 4 <= b.size()) {
    if (b[i] != 0xFF) return std::nullopt;
    const std::uint8_t marker = b[i + 1];
    if (marker == 0xFF) {  // fill byte
      ++i;
      continue;
    }
    if (marker == 0xD8 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) {  // no length
      i += 2;
      continue;
    }
    if (marker == 0xD9 || marker == 0xDA) return std::nullopt;  // EOI, SOS before any SOF
    const std::size_t length = be16(b.data() + i + 2);
    if (length < 2) return std::nullopt;
    const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof) {
      if (length < 7 || i + 9 > b.size()) return std::nullopt;
      return EncodedSize{"JPEG", be16(b.data() + i + 7), be16(b.data() + i + 5)};
    }
    i += 2 + length;
  }
  return std::nullopt;
}

}  // namespace

std::optional<EncodedSize> encoded_size(std::span<const std::uint8_t> bytes) {
  if (auto png = png_size(bytes)) return png;
  return jpeg_size(bytes);
}

std::uint64_t max_image_pixels() {
  if (const char* env = std::getenv("DIVCAM_MAX_IMAGE_PIXELS"); env != nullptr && *env != '\0') {
    std::uint64_t value = 0;
    const char* end = env + std::strlen(env);
    const auto [ptr, ec] = std::from_chars(env, end, value);
    if (ec == std::errc{} && ptr == end && value > 0) return value;
    throw Error("DIVCAM_MAX_IMAGE_PIXELS must be a positive whole number of pixels, got '" + std::string(env) + "'");
  }
  return kDefaultMaxImagePixels;
}

void check_encoded_image(std::span<const std::uint8_t> bytes, const std::string& what, std::uint64_t max_pixels) {
  if (const auto size = encoded_size(bytes)) {
    const std::uint64_t pixels = std::uint64_t{size->width} * size->height;
    if (pixels > max_pixels)
      throw Error(what + ": the " + size->format + " header declares " + std::to_string(size->width) + "x" +
                  std::to_string(size->height) + " = " + std::to_string(pixels) + " pixels, more than the limit of " +
                  std::to_string(max_pixels) + " (DIVCAM_MAX_IMAGE_PIXELS); not decoded");
  }
  if (is_jpeg(bytes)) {
    std::size_t end = bytes.size();
    while (end > 0 && bytes[end - 1] == 0) --end;  // drivers pad MJPEG buffers with zeros
    if (end < 4 || bytes[end - 2] != 0xFF || bytes[end - 1] != 0xD9)
      throw Error(what + ": the JPEG of " + std::to_string(bytes.size()) +
                  " bytes does not end with EOI (FF D9): truncated");
  }
}

cv::Mat decode_image(std::span<const std::uint8_t> bytes, int flags, const std::string& what) {
  check_encoded_image(bytes, what);
  if (bytes.empty()) throw Error(what + ": empty, not an image");
  if (bytes.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw Error(what + ": " + std::to_string(bytes.size()) + " bytes, more than an encoded image may have");
  const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<std::uint8_t*>(bytes.data()));
  cv::Mat decoded;
  try {
    decoded = cv::imdecode(buffer, flags);
  } catch (const cv::Exception& e) {
    throw Error(what + ": does not decode: " + e.what());
  }
  if (decoded.empty()) throw Error(what + ": does not decode as an image");
  return decoded;
}

cv::Mat read_image(const std::string& path, int flags) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open the image");
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error(path + ": cannot read the image");
  return decode_image(bytes, flags, path);
}

}  // namespace divcam::image
