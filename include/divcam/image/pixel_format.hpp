// The pixel formats divcam handles, named and laid out as V4L2 defines them.
//
// A format is added here (the enum) and in the table of pixel_format.cpp (its name, V4L2
// code, bytes per pixel and chroma layout); every list of formats in help texts and errors
// is made from that table (format_names, fourcc_names), and so are the sizes and the
// even-width rule below, so a new format appears in all of them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace divcam::image {

enum class PixelFormat : std::uint8_t {
  GREY,    // 8-bit luma
  YUYV,    // packed 4:2:2, Y0 U Y1 V
  UYVY,    // packed 4:2:2, U Y0 V Y1
  NV12,    // planar Y, then interleaved UV at half resolution
  YUV420,  // planar Y, U, V (I420)
  BGR24,   // packed B G R (OpenCV's native order)
  MJPEG,   // compressed: one JPEG per frame, variable size
};

// The V4L2 four-character code (v4l2_fourcc) of a format.
std::uint32_t fourcc(PixelFormat format);
std::optional<PixelFormat> from_fourcc(std::uint32_t code);

// "GREY", "YUYV", ... and back (case-insensitive).
std::string_view name(PixelFormat format);
std::optional<PixelFormat> parse_pixel_format(std::string_view text);

// Every format, in the table's order (GREY first).
std::span<const PixelFormat> pixel_formats();
// The names of `formats` joined by ", " ("GREY, YUYV, UYVY"), for help texts and errors.
std::string format_names(std::span<const PixelFormat> formats = pixel_formats());
// The V4L2 four-character codes of every format joined by ", " ("GREY, YUYV, ..., MJPG").
std::string fourcc_names();
// Any V4L2 code as four characters, for lists and errors ("YUYV", "BA81", "Y10 " with
// its padding space, as v4l2-ctl shows it): its bytes lowest first, a byte outside
// printable ASCII as '?', so that a corrupt or foreign code puts no control character
// into a terminal or a log.
std::string fourcc_text(std::uint32_t code);

bool is_compressed(PixelFormat format);
// True for the formats whose chroma is shared by horizontal pixel pairs (4:2:2 and 4:2:0):
// their width must be even.
bool needs_even_width(PixelFormat format);
// True for the 4:2:0 formats, whose chroma rows are shared by pairs of rows: what converts
// them whole (remap, the encoders) needs an even height.
bool needs_even_height(PixelFormat format);

// Minimal bytes per row of plane 0 for a width (no padding).
std::size_t min_stride(PixelFormat format, int width);
// Bytes of a whole frame with `stride` bytes per row of plane 0 (chroma planes of NV12
// and YUV420 follow with the same, resp. half, stride). Not defined for MJPEG.
std::size_t frame_bytes(PixelFormat format, int width, int height, std::size_t stride);

}  // namespace divcam::image
