// divcam's own frame message: one raw frame exactly as captured. Recordings use it for
// the formats Foxglove's image schemas have no encoding for (YUV420; foxglove_image.hpp
// carries the others), and older recordings for every frame.
//
// Schema name "divcam.RawFrame", schema and message encoding "x-divcam-rawframe"
// (a custom encoding, hence the "x-" prefix the MCAP spec asks for). Little-endian:
//
//   offset size  field
//   0      4     pixel format: V4L2 fourcc, e.g. 'Y','U','Y','V'
//   4      4     width in pixels (uint32)
//   8      4     height in pixels (uint32)
//   12     4     stride: bytes per row of plane 0 (uint32; 0 for MJPEG)
//   16     8     capture timestamp in ns (int64, CLOCK_MONOTONIC for live cameras)
//   24     8     sequence number of the source (uint64; gaps are dropped frames)
//   32     ...   the frame bytes, all planes as laid out by the source (MJPEG: one JPEG)
//
// docs/recording-format.md describes the whole recording.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include "divcam/image/frame.hpp"

namespace divcam::record {

inline constexpr std::string_view kFrameSchemaName = "divcam.RawFrame";
inline constexpr std::string_view kFrameEncoding = "x-divcam-rawframe";
inline constexpr std::size_t kFrameHeaderBytes = 32;

// The Schema record's data: the layout above as text, for people opening the file in
// other tools.
std::string_view frame_schema_text();

using FrameHeaderBytes = std::array<std::uint8_t, kFrameHeaderBytes>;
FrameHeaderBytes encode_frame_header(const image::FrameView& frame, const image::FrameInfo& info);

struct FrameMessage {
  image::FrameView view;  // points into the message
  image::FrameInfo info;
};

// Decodes a frame message. Throws divcam::Error when the header is short, the fourcc is
// not a divcam format, the size is implausible, or the byte count does not match the
// format, size and stride.
FrameMessage decode_frame_message(std::span<const std::uint8_t> message);

}  // namespace divcam::record
