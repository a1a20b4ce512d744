// Frames as ROS 2's sensor_msgs/msg/Image and, for MJPEG, sensor_msgs/msg/CompressedImage:
// MCAP schema encoding "ros2msg" (the .msg definition with its dependencies
// std_msgs/Header and builtin_interfaces/Time appended, each after a line of 80 '=' and
// "MSG: <type>"), message encoding "cdr" (little-endian CDR, encapsulation header
// 00 01 00 00, fields aligned relative to its end). Image:
//
//   std_msgs/Header header        builtin_interfaces/Time stamp (int32 sec,
//                                 uint32 nanosec), string frame_id
//   uint32 height, uint32 width
//   string encoding               sensor_msgs/image_encodings.hpp's names
//   uint8 is_bigendian
//   uint32 step                   bytes per row
//   uint8[] data
//
// CompressedImage: std_msgs/Header header, string format ("jpeg"), uint8[] data.
//
// docs/recording-format.md describes the recording around it.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "divcam/image/frame.hpp"
#include "divcam/record/foxglove_image.hpp"

namespace divcam::record {

inline constexpr std::string_view kRos2ImageSchemaName = "sensor_msgs/msg/Image";
inline constexpr std::string_view kRos2CompressedImageSchemaName = "sensor_msgs/msg/CompressedImage";
inline constexpr std::string_view kRos2MsgEncoding = "ros2msg";
inline constexpr std::string_view kCdrEncoding = "cdr";

// The Schema record data: the ros2msg texts of sensor_msgs/msg/Image and CompressedImage.
std::string_view ros2_image_schema();
std::string_view ros2_compressed_image_schema();

// The encoding divcam writes a frame as: GREY "mono8", YUYV "yuv422_yuy2", UYVY "yuv422",
// BGR24 "bgr8", NV12 "nv12" (of even height); nullopt for the other formats.
std::optional<std::string_view> ros2_image_encoding(const image::FrameView& frame);

// The CDR bytes of an Image (a frame with a ros2_image_encoding) or a CompressedImage
// (MJPEG, format "jpeg") message before the frame's bytes, ending with the data
// sequence's length, so that a writer emits the pixels from the frame's own buffer. The
// stamp is `timestamp_ns` (0 .. 2^31 s). Throws divcam::Error for a frame without an
// encoding or a time beyond the stamp's range. Replaces the contents of `out`.
void encode_ros2_image_prefix(const image::FrameView& frame, std::int64_t timestamp_ns, std::string_view frame_id,
                              std::vector<std::uint8_t>& out);

// Reads CDR and CDR2 messages of either byte order, the encodings of image_encoding
// (foxglove_image.hpp lists them). A stamp of 0 (one never set) is no timestamp. Throws
// divcam::Error naming what is wrong: a message cut short, another encapsulation or
// encoding, a size, step or byte count that does not fit.
ImageMessage decode_ros2_image(std::span<const std::uint8_t> message);
// The formats of decode_compressed_image (foxglove_image.hpp), the same way.
ImageMessage decode_ros2_compressed_image(std::span<const std::uint8_t> message,
                                          std::optional<ImageSize> headerless_size = std::nullopt);

}  // namespace divcam::record
