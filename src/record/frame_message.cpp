#include "divcam/record/frame_message.hpp"

#include <string>

#include "divcam/core/error.hpp"
#include "divcam/image/pixel_format.hpp"
#include "frame_check.hpp"
#include "wire.hpp"

namespace divcam::record {
namespace {

// Larger than any sensor divcam meets; keeps stride * height far from overflow.
constexpr std::uint32_t kMaxDimension = 1 << 15;

}  // namespace

std::string_view frame_schema_text() {
  static const std::string text =
      "divcam.RawFrame: one raw frame exactly as captured, little-endian.\n"
      "uint32 fourcc      V4L2 pixel format code (" + image::fourcc_names() + ")\n"
      "uint32 width       pixels\n"
      "uint32 height      pixels\n"
      "uint32 stride      bytes per row of plane 0 (0 for MJPG)\n"
      "int64  timestamp   capture time, ns\n"
      "uint64 sequence    source frame counter; gaps are dropped frames\n"
      "bytes  data        the rest of the message: all planes (MJPG: one JPEG)\n";
  return text;
}

FrameHeaderBytes encode_frame_header(const image::FrameView& frame, const image::FrameInfo& info) {
  std::vector<std::uint8_t> bytes;
  bytes.reserve(kFrameHeaderBytes);
  wire::Encoder e(bytes);
  e.u32(image::fourcc(frame.format));
  e.u32(static_cast<std::uint32_t>(frame.width));
  e.u32(static_cast<std::uint32_t>(frame.height));
  e.u32(static_cast<std::uint32_t>(frame.stride));
  e.u64(static_cast<std::uint64_t>(info.timestamp_ns));
  e.u64(info.sequence);
  FrameHeaderBytes out{};
  std::copy(bytes.begin(), bytes.end(), out.begin());
  return out;
}

image::FrameView checked_frame_view(image::PixelFormat format, std::uint32_t width, std::uint32_t height,
                                    std::uint32_t stride, std::span<const std::uint8_t> data, std::string_view what) {
  const std::string name(image::name(format));
  if (width == 0 || height == 0 || width > kMaxDimension || height > kMaxDimension)
    throw Error(std::string(what) + " has size " + std::to_string(width) + "x" + std::to_string(height) +
                "; each side must be 1.." + std::to_string(kMaxDimension));
  if (image::needs_even_width(format) && width % 2 != 0)
    throw Error(name + " " + std::string(what) + " has odd width " + std::to_string(width));
  if (image::is_compressed(format)) {
    if (data.empty()) throw Error("MJPEG " + std::string(what) + " carries no JPEG bytes");
  } else {
    const auto w = static_cast<int>(width);
    const auto h = static_cast<int>(height);
    if (stride < image::min_stride(format, w) || stride > 8 * image::min_stride(format, w))
      throw Error(name + " " + std::string(what) + " of width " + std::to_string(width) + " has stride " +
                  std::to_string(stride) + "; expected " + std::to_string(image::min_stride(format, w)) +
                  " or a little more");
    const auto need = image::frame_bytes(format, w, h, stride);
    if (data.size() != need)
      throw Error(name + " " + std::to_string(width) + "x" + std::to_string(height) + " " + std::string(what) +
                  " with stride " + std::to_string(stride) + " carries " + std::to_string(data.size()) +
                  " bytes; expected " + std::to_string(need));
  }
  return {format, static_cast<int>(width), static_cast<int>(height), stride, data};
}

FrameMessage decode_frame_message(std::span<const std::uint8_t> message) {
  if (message.size() < kFrameHeaderBytes)
    throw Error("frame message of " + std::to_string(message.size()) + " bytes is shorter than its " +
                std::to_string(kFrameHeaderBytes) + "-byte header");
  wire::Decoder d(message, "frame message");
  const std::uint32_t code = d.u32();
  const std::uint32_t width = d.u32();
  const std::uint32_t height = d.u32();
  const std::uint32_t stride = d.u32();
  FrameMessage out;
  out.info.timestamp_ns = static_cast<std::int64_t>(d.u64());
  out.info.sequence = d.u64();
  const auto format = image::from_fourcc(code);
  if (!format)
    throw Error("frame message has pixel format '" + image::fourcc_text(code) +
                "'; divcam knows " + image::fourcc_names());
  out.view = checked_frame_view(*format, width, height, stride, d.rest(), "frame message");
  return out;
}

}  // namespace divcam::record
