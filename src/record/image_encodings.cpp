#include "image_encodings.hpp"

#include <array>
#include <string>

#include "divcam/core/error.hpp"
#include "divcam/image/decode.hpp"
#include "frame_check.hpp"

namespace divcam::record {
namespace {

using image::PixelFormat;

constexpr std::array<ImageEncoding, 10> kEncodings{{{"mono8", PixelFormat::GREY},
                                                    {"8UC1", PixelFormat::GREY},
                                                    {"yuyv", PixelFormat::YUYV},
                                                    {"yuv422_yuy2", PixelFormat::YUYV},
                                                    {"uyvy", PixelFormat::UYVY},
                                                    {"yuv422", PixelFormat::UYVY},
                                                    {"nv12", PixelFormat::NV12},
                                                    {"bgr8", PixelFormat::BGR24},
                                                    {"8UC3", PixelFormat::BGR24},
                                                    {"rgb8", PixelFormat::BGR24, true}}};

}  // namespace

const ImageEncoding& image_encoding(std::string_view name, std::string_view what) {
  for (const auto& e : kEncodings)
    if (e.name == name) return e;
  std::string names;
  for (const auto& e : kEncodings) names += (names.empty() ? "" : ", ") + std::string(e.name);
  throw Error(std::string(what) + " encoding '" + std::string(name) + "' is not one divcam reads (" + names + ")");
}

std::optional<std::string_view> written_encoding(const image::FrameView& frame, EncodingNames names) {
  const bool ros = names == EncodingNames::ros;
  switch (frame.format) {
    case PixelFormat::GREY: return "mono8";
    case PixelFormat::YUYV: return ros ? "yuv422_yuy2" : "yuyv";
    case PixelFormat::UYVY: return ros ? "yuv422" : "uyvy";
    case PixelFormat::BGR24: return "bgr8";
    case PixelFormat::NV12:
      if (frame.height % 2 == 0) return "nv12";
      return std::nullopt;
    default: return std::nullopt;
  }
}

image::FrameView jpeg_view(const std::string& format, std::span<const std::uint8_t> data,
                           std::optional<ImageSize> headerless, std::string_view what) {
  const bool jpeg = format == "jpeg" || format == "jpg" || format.find("; jpeg compressed") != std::string::npos;
  if (!jpeg)
    throw Error(std::string(what) + " format '" + format + "' is not one divcam reads (jpeg, jpg, or ROS's '<fmt>; jpeg compressed <fmt>')");
  std::optional<ImageSize> size = headerless;
  if (const auto header = image::encoded_size(data); header && std::string_view(header->format) == "JPEG")
    size = ImageSize{header->width, header->height};
  if (!size)
    throw Error(std::string(what) + " of " + std::to_string(data.size()) +
                " bytes is not a JPEG with a frame header (no SOI and SOFn markers)");
  return checked_frame_view(PixelFormat::MJPEG, size->width, size->height, 0, data, what);
}

}  // namespace divcam::record
