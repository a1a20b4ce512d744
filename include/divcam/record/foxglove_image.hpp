// Frames as Foxglove's image schemas, protobuf-encoded (MCAP message and schema encoding
// "protobuf", the schema data a FileDescriptorSet): foxglove.RawImage for uncompressed
// frames, foxglove.CompressedImage for MJPEG. Field numbers and types are those of
// src/record/proto/foxglove/*.proto, Foxglove's published definitions.
//
//   RawImage:         timestamp 1 (google.protobuf.Timestamp), frame_id 7, width 2,
//                     height 3 (fixed32), encoding 4, step 5 (fixed32), data 6
//   CompressedImage:  timestamp 1, frame_id 4, format 3, data 2
//
// docs/recording-format.md describes the recording around them.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "divcam/image/frame.hpp"

namespace divcam::record {

inline constexpr std::string_view kProtobufEncoding = "protobuf";
inline constexpr std::string_view kRawImageSchemaName = "foxglove.RawImage";
inline constexpr std::string_view kCompressedImageSchemaName = "foxglove.CompressedImage";

// The Schema record data of each: a serialized google.protobuf.FileDescriptorSet.
std::span<const std::uint8_t> raw_image_schema();
std::span<const std::uint8_t> compressed_image_schema();

// The RawImage encoding divcam writes a frame as: GREY "mono8", YUYV "yuyv", UYVY
// "uyvy", BGR24 "bgr8", NV12 "nv12" (Foxglove's NV12 has an even height); nullopt for
// MJPEG (a CompressedImage) and for what Foxglove has no encoding for (YUV420, NV12 of
// odd height), which divcam records as divcam.RawFrame.
std::optional<std::string_view> raw_image_encoding(const image::FrameView& frame);

// The bytes of a RawImage (an uncompressed frame with a raw_image_encoding) or a
// CompressedImage (MJPEG, format "jpeg") message before the frame's bytes: every field,
// then the tag and length of `data`, which comes last on the wire so that a writer can
// emit the pixels from the frame's own buffer. `timestamp_ns` (>= 0) is the capture
// time. Replaces the contents of `out`.
void encode_image_prefix(const image::FrameView& frame, std::int64_t timestamp_ns, std::string_view frame_id,
                         std::vector<std::uint8_t>& out);

struct ImageMessage {
  image::FrameView view;  // points into the message
  // An "rgb8" image: `view` is BGR24 with red and blue exchanged; the reader swaps them.
  bool red_blue_swapped = false;
  std::optional<std::int64_t> timestamp_ns;  // the timestamp field, when the message has one
};

// RawImage encodings read: mono8 and 8UC1, yuyv and yuv422_yuy2, uyvy and yuv422, nv12,
// bgr8 and 8UC3, rgb8. Throws divcam::Error naming what is wrong: a malformed protobuf
// field, another encoding, a size, step or byte count that does not fit.
ImageMessage decode_raw_image(std::span<const std::uint8_t> message);
struct ImageSize {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
};
// CompressedImage formats read: "jpeg", "jpg" and ROS's "<fmt>; jpeg compressed <fmt>".
// The size comes from the JPEG's frame header (SOFn marker); a JPEG without a readable
// one (a camera's corrupt frame, recorded as it came) gets `headerless_size` when given,
// so that it fails where a live camera's would: at decoding. Throws divcam::Error.
ImageMessage decode_compressed_image(std::span<const std::uint8_t> message,
                                     std::optional<ImageSize> headerless_size = std::nullopt);

}  // namespace divcam::record
