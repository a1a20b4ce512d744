#include "divcam/image/pixel_format.hpp"

#include <algorithm>
#include <array>
#include <cctype>

#include "divcam/core/error.hpp"

namespace divcam::image {
namespace {

constexpr std::uint32_t code(char a, char b, char c, char d) {
  return static_cast<std::uint32_t>(a) | (static_cast<std::uint32_t>(b) << 8) |
         (static_cast<std::uint32_t>(c) << 16) | (static_cast<std::uint32_t>(d) << 24);
}

enum class Chroma : std::uint8_t {
  full,        // every pixel its own colour (or none: GREY)
  packed_422,  // within the row: a pixel pair shares one U and one V
  planar_420,  // after the Y plane, half-height chroma rows: a 2x2 block shares one U and one V
  compressed,  // no fixed layout (a JPEG per frame)
};

struct FormatInfo {
  PixelFormat format;
  std::string_view name;
  std::uint32_t fourcc;       // as linux/videodev2.h: V4L2_PIX_FMT_*
  std::size_t pixel_bytes;    // per pixel of plane 0 (Y for the planar formats)
  Chroma chroma;
};

constexpr std::array<FormatInfo, 7> kFormats{{
    {PixelFormat::GREY, "GREY", code('G', 'R', 'E', 'Y'), 1, Chroma::full},
    {PixelFormat::YUYV, "YUYV", code('Y', 'U', 'Y', 'V'), 2, Chroma::packed_422},
    {PixelFormat::UYVY, "UYVY", code('U', 'Y', 'V', 'Y'), 2, Chroma::packed_422},
    {PixelFormat::NV12, "NV12", code('N', 'V', '1', '2'), 1, Chroma::planar_420},
    {PixelFormat::YUV420, "YUV420", code('Y', 'U', '1', '2'), 1, Chroma::planar_420},
    {PixelFormat::BGR24, "BGR24", code('B', 'G', 'R', '3'), 3, Chroma::full},
    {PixelFormat::MJPEG, "MJPEG", code('M', 'J', 'P', 'G'), 0, Chroma::compressed},
}};

constexpr bool in_enum_order() {
  for (std::size_t i = 0; i < kFormats.size(); ++i)
    if (static_cast<std::size_t>(kFormats[i].format) != i) return false;
  return true;
}
static_assert(in_enum_order(), "info() indexes kFormats by the enum");

constexpr std::array<PixelFormat, kFormats.size()> kAll = [] {
  std::array<PixelFormat, kFormats.size()> all{};
  for (std::size_t i = 0; i < kFormats.size(); ++i) all[i] = kFormats[i].format;
  return all;
}();

const FormatInfo& info(PixelFormat format) {
  return kFormats[static_cast<std::size_t>(format)];
}

}  // namespace

std::uint32_t fourcc(PixelFormat format) { return info(format).fourcc; }

std::optional<PixelFormat> from_fourcc(std::uint32_t value) {
  for (const auto& f : kFormats)
    if (f.fourcc == value) return f.format;
  return std::nullopt;
}

std::string_view name(PixelFormat format) { return info(format).name; }

std::optional<PixelFormat> parse_pixel_format(std::string_view text) {
  std::string upper(text);
  std::transform(upper.begin(), upper.end(), upper.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  for (const auto& f : kFormats)
    if (f.name == upper) return f.format;
  return std::nullopt;
}

std::span<const PixelFormat> pixel_formats() { return kAll; }

std::string format_names(std::span<const PixelFormat> formats) {
  std::string out;
  for (const PixelFormat f : formats) out += (out.empty() ? "" : ", ") + std::string(name(f));
  return out;
}

std::string fourcc_text(std::uint32_t code) {
  std::string text;
  for (int shift = 0; shift < 32; shift += 8) {
    const auto byte = static_cast<unsigned char>((code >> shift) & 0xFF);
    text += (byte >= 0x20 && byte < 0x7F) ? static_cast<char>(byte) : '?';
  }
  return text;
}

std::string fourcc_names() {
  std::string out;
  for (const auto& f : kFormats) out += (out.empty() ? "" : ", ") + fourcc_text(f.fourcc);
  return out;
}

bool is_compressed(PixelFormat format) { return info(format).chroma == Chroma::compressed; }

bool needs_even_width(PixelFormat format) {
  const Chroma chroma = info(format).chroma;
  return chroma == Chroma::packed_422 || chroma == Chroma::planar_420;
}

bool needs_even_height(PixelFormat format) { return info(format).chroma == Chroma::planar_420; }

std::size_t min_stride(PixelFormat format, int width) {
  return info(format).pixel_bytes * static_cast<std::size_t>(width);
}

std::size_t frame_bytes(PixelFormat format, int /*width*/, int height, std::size_t stride) {
  if (is_compressed(format)) throw Error("frame_bytes is undefined for " + std::string(name(format)));
  const auto h = static_cast<std::size_t>(height);
  // 4:2:0: the Y plane, then (h + 1) / 2 chroma rows of `stride` bytes (NV12's interleaved
  // UV; YUV420's U and V planes of stride / 2 each).
  if (info(format).chroma == Chroma::planar_420) return stride * h + stride * ((h + 1) / 2);
  return stride * h;
}

}  // namespace divcam::image
