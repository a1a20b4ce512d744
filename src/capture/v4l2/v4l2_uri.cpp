#include <charconv>
#include <cmath>

#include "divcam/capture/live_uri.hpp"
#include "v4l2/v4l2_source.hpp"
#include "divcam/core/error.hpp"

namespace divcam::capture {

V4l2Options parse_v4l2_uri(const std::string& uri) {
  const LiveUri parts = parse_live_uri(uri, "v4l2:");
  V4l2Options options;
  options.path = parts.target.starts_with("by-id:") ? "/dev/v4l/by-id/" + parts.target.substr(6) : parts.target;
  if (options.path.empty() || options.path.back() == '/' || options.path.back() == ':')
    throw Error("'" + uri + "' names no device; use v4l2:/dev/videoN or v4l2:by-id:NAME");
  apply_stream_keys(parts, options);
  for (const auto& [name, value] : parts.controls) {
    if (value != std::floor(value)) {
      char text[32];
      const auto end = std::to_chars(text, text + sizeof text, value).ptr;
      throw Error("'" + uri + "': V4L2 control values are integers, got ctrl." + name + "=" +
                  std::string(text, end));
    }
    if (!(value >= -0x1p63 && value < 0x1p63))  // the cast would be undefined
      throw Error("'" + uri + "': V4L2 control values are 64-bit integers, ctrl." + name + " is out of range");
    options.controls[name] = static_cast<std::int64_t>(value);
  }
  return options;
}

std::unique_ptr<FrameSource> open_v4l2_source(const std::string& uri, const SourceOptions& options) {
  auto v4l2 = parse_v4l2_uri(uri);
  v4l2.max_frames = options.max_frames;
  return std::make_unique<V4l2Source>(std::move(v4l2));
}

}  // namespace divcam::capture
