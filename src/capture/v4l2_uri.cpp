#include "divcam/capture/v4l2_uri.hpp"

#include <charconv>
#include <cmath>

#include "divcam/capture/v4l2_source.hpp"
#include "divcam/core/error.hpp"

namespace divcam::capture {

LiveUri split_live_uri(const std::string& uri, std::string_view scheme) {
  if (!uri.starts_with(scheme)) throw Error("'" + uri + "' does not start with " + std::string(scheme));
  const auto query = uri.find('?');
  LiveUri parts;
  parts.target = uri.substr(scheme.size(), query == std::string::npos ? std::string::npos : query - scheme.size());
  if (query == std::string::npos) return parts;
  for (std::size_t begin = query + 1; begin <= uri.size();) {
    const auto end = std::min(uri.find('&', begin), uri.size());
    const std::string item = uri.substr(begin, end - begin);
    const auto equals = item.find('=');
    if (equals == std::string::npos || equals == 0)
      throw Error("'" + uri + "': options are key=value, got '" + item + "'");
    parts.options.emplace_back(item.substr(0, equals), item.substr(equals + 1));
    begin = end + 1;
  }
  return parts;
}

double parse_uri_number(const std::string& uri, const std::string& key, const std::string& value) {
  double number = 0;
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), number);
  if (error != std::errc{} || end != value.data() + value.size() || !std::isfinite(number))
    throw Error("'" + uri + "': " + key + " must be a number, got '" + value + "'");
  return number;
}

image::PixelFormat parse_uri_format(const std::string& uri, const std::string& value) {
  const auto format = image::parse_pixel_format(value);
  if (!format)
    throw Error("'" + uri + "': unknown format '" + value + "'; allowed are GREY, YUYV, UYVY, NV12, YUV420, BGR24, MJPEG");
  return *format;
}

std::pair<int, int> parse_uri_size(const std::string& uri, const std::string& value) {
  int width = 0, height = 0;
  const char* const last = value.data() + value.size();
  const auto w = std::from_chars(value.data(), last, width);
  const auto h = (w.ec == std::errc{} && w.ptr != last && *w.ptr == 'x') ? std::from_chars(w.ptr + 1, last, height)
                                                                          : std::from_chars_result{w.ptr, std::errc::invalid_argument};
  if (h.ec != std::errc{} || h.ptr != last || width <= 0 || height <= 0 || width > 16384 || height > 16384)
    throw Error("'" + uri + "': size must be WxH with positive integers up to 16384, got '" + value + "'");
  return {width, height};
}

unsigned parse_uri_buffers(const std::string& uri, const std::string& value) {
  const double count = parse_uri_number(uri, "buffers", value);
  if (count < 1 || count > 32 || count != std::floor(count))
    throw Error("'" + uri + "': buffers must be a whole number from 1 to 32, got '" + value + "'");
  return static_cast<unsigned>(count);
}

V4l2Options parse_v4l2_uri(const std::string& uri) {
  const auto parts = split_live_uri(uri, "v4l2:");
  V4l2Options options;
  options.path = parts.target.starts_with("by-id:") ? "/dev/v4l/by-id/" + parts.target.substr(6) : parts.target;
  if (options.path.empty() || options.path.back() == '/' || options.path.back() == ':')
    throw Error("'" + uri + "' names no device; use v4l2:/dev/videoN or v4l2:by-id:NAME");
  for (const auto& [key, value] : parts.options) {
    if (key == "format") {
      options.format = parse_uri_format(uri, value);
    } else if (key == "size") {
      std::tie(options.width, options.height) = parse_uri_size(uri, value);
    } else if (key == "fps") {
      options.fps = parse_uri_number(uri, key, value);
      if (!(options.fps > 0.0)) throw Error("'" + uri + "': fps must be positive, got '" + value + "'");
    } else if (key == "buffers") {
      options.buffer_count = parse_uri_buffers(uri, value);
    } else if (key == "raw") {
      options.decode_mjpeg = parse_uri_number(uri, key, value) == 0.0;
    } else if (key.starts_with("ctrl.") && key.size() > 5) {
      const double number = parse_uri_number(uri, key, value);
      if (number != std::floor(number)) throw Error("'" + uri + "': V4L2 control values are integers, got '" + value + "'");
      options.controls[key.substr(5)] = static_cast<std::int64_t>(number);
    } else {
      throw Error("'" + uri + "': unknown option '" + key + "'; allowed are format, size, fps, buffers, raw and ctrl.NAME");
    }
  }
  return options;
}

std::unique_ptr<FrameSource> open_v4l2_source(const std::string& rest, const SourceOptions& options) {
  auto v4l2 = parse_v4l2_uri("v4l2:" + rest);
  v4l2.max_frames = options.max_frames;
  return std::make_unique<V4l2Source>(std::move(v4l2));
}

}  // namespace divcam::capture
