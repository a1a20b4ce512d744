// Live-source URIs, `SCHEME:TARGET?key=value&key=value`: the one parser of the option keys
// the V4L2 and libcamera backends share (each then interprets the target and the control
// values its own way).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "divcam/image/pixel_format.hpp"

namespace divcam::capture {

struct LiveUri {
  std::string target;                       // between the scheme and '?'
  std::optional<image::PixelFormat> format; // format=
  int width = 0, height = 0;                // size=WxH (0: not given)
  double fps = 0.0;                         // fps= (0: not given)
  std::optional<unsigned> buffers;          // buffers=N, 1 to 32
  bool raw = false;                         // raw=1: keep MJPEG undecoded
  std::vector<std::pair<std::string, double>> controls;  // ctrl.NAME=VALUE, in URI order
};

// Throws divcam::Error naming the URI and the bad part: a missing scheme, an option that
// is not key=value, an unknown key or a value out of range.
LiveUri parse_live_uri(const std::string& uri, std::string_view scheme);

// Sets the stream options both backends' option structs name alike from `parts`.
template <class Options>
void apply_stream_keys(const LiveUri& parts, Options& options) {
  options.format = parts.format;
  options.width = parts.width;
  options.height = parts.height;
  options.fps = parts.fps;
  options.buffer_count = parts.buffers.value_or(options.buffer_count);
  options.decode_mjpeg = !parts.raw;
}

}  // namespace divcam::capture
