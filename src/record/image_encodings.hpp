// The image encoding names and compressed formats divcam reads from foxglove.RawImage and sensor_msgs/msg/Image,
// which share ROS's names (sensor_msgs/image_encodings.hpp) and add a few of their own.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "divcam/image/frame.hpp"
#include "divcam/record/foxglove_image.hpp"

namespace divcam::record {

struct ImageEncoding {
  std::string_view name;
  image::PixelFormat format;
  // "rgb8": the pixels are BGR24 with red and blue exchanged; the reader swaps them.
  bool red_blue_swapped = false;
};

// mono8 and 8UC1, yuyv and yuv422_yuy2 (YUYV), uyvy and yuv422 (UYVY), nv12, bgr8 and
// 8UC3, rgb8. Throws divcam::Error naming `what` (the message type), the encoding and the
// encodings read.
const ImageEncoding& image_encoding(std::string_view name, std::string_view what);

// The name divcam writes a frame's encoding as: mono8 (GREY), bgr8 (BGR24) and nv12 (NV12
// of even height) in both; YUYV and UYVY as Foxglove names them (yuyv, uyvy) or as ROS
// does (yuv422_yuy2, yuv422). nullopt for the other formats.
enum class EncodingNames : std::uint8_t { foxglove, ros };
std::optional<std::string_view> written_encoding(const image::FrameView& frame, EncodingNames names);

}  // namespace divcam::record

namespace divcam::record {

// A compressed image's JPEG as an MJPEG frame view. Formats read: "jpeg", "jpg" and ROS's
// "<fmt>; jpeg compressed <fmt>". The size comes from the JPEG's frame header (SOFn);
// one without a readable header gets `headerless` when given. Throws divcam::Error
// naming `what` (the message type).
image::FrameView jpeg_view(const std::string& format, std::span<const std::uint8_t> data,
                           std::optional<ImageSize> headerless, std::string_view what);

}  // namespace divcam::record
