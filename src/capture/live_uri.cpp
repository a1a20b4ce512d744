#include "divcam/capture/live_uri.hpp"

#include <charconv>
#include <cmath>
#include <tuple>

#include "divcam/capture/frame_source.hpp"
#include "divcam/core/error.hpp"
#include "divcam/image/pixel_format.hpp"

namespace divcam::capture {
namespace {

double parse_number(const std::string& uri, const std::string& key, const std::string& value) {
  double number = 0;
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), number);
  if (error != std::errc{} || end != value.data() + value.size() || !std::isfinite(number))
    throw Error("'" + uri + "': " + key + " must be a number, got '" + value + "'");
  return number;
}

image::PixelFormat parse_format(const std::string& uri, const std::string& value) {
  const auto format = image::parse_pixel_format(value);
  if (!format)
    throw Error("'" + uri + "': unknown format '" + value + "'; allowed are " + image::format_names());
  return *format;
}

std::pair<int, int> parse_size(const std::string& uri, const std::string& value) {
  int width = 0, height = 0;
  const char* const last = value.data() + value.size();
  const auto w = std::from_chars(value.data(), last, width);
  const auto h = (w.ec == std::errc{} && w.ptr != last && *w.ptr == 'x') ? std::from_chars(w.ptr + 1, last, height)
                                                                          : std::from_chars_result{w.ptr, std::errc::invalid_argument};
  if (h.ec != std::errc{} || h.ptr != last || width <= 0 || height <= 0 || width > 16384 || height > 16384)
    throw Error("'" + uri + "': size must be WxH with positive integers up to 16384, got '" + value + "'");
  return {width, height};
}

unsigned parse_buffers(const std::string& uri, const std::string& value) {
  const double count = parse_number(uri, "buffers", value);
  if (count < 1 || count > 32 || count != std::floor(count))
    throw Error("'" + uri + "': buffers must be a whole number from 1 to 32, got '" + value + "'");
  return static_cast<unsigned>(count);
}

void apply_option(LiveUri& parts, const std::string& uri, const std::string& key, const std::string& value) {
  if (key == "format") {
    parts.format = parse_format(uri, value);
  } else if (key == "size") {
    std::tie(parts.width, parts.height) = parse_size(uri, value);
  } else if (key == "fps") {
    parts.fps = parse_number(uri, key, value);
    if (!(parts.fps > 0.0)) throw Error("'" + uri + "': fps must be positive, got '" + value + "'");
  } else if (key == "buffers") {
    parts.buffers = parse_buffers(uri, value);
  } else if (key == "raw") {
    parts.raw = parse_number(uri, key, value) != 0.0;
  } else if (key.starts_with("ctrl.") && key.size() > 5) {
    parts.controls.emplace_back(key.substr(5), parse_number(uri, key, value));
  } else {
    throw Error("'" + uri + "': unknown option '" + key + "'; allowed are format, size, fps, buffers, raw and ctrl.NAME");
  }
}

}  // namespace

LiveUri parse_live_uri(const std::string& uri, std::string_view scheme) {
  const SourceUri split = split_source_uri(uri);
  if (split.scheme != scheme) throw Error("'" + uri + "' does not start with " + std::string(scheme));
  const auto query = uri.find('?');
  LiveUri parts;
  parts.target = split.rest.substr(0, split.rest.find('?'));
  if (query == std::string::npos) return parts;
  for (std::size_t begin = query + 1; begin <= uri.size();) {
    const auto end = std::min(uri.find('&', begin), uri.size());
    const std::string item = uri.substr(begin, end - begin);
    const auto equals = item.find('=');
    if (equals == std::string::npos || equals == 0)
      throw Error("'" + uri + "': options are key=value, got '" + item + "'");
    apply_option(parts, uri, item.substr(0, equals), item.substr(equals + 1));
    begin = end + 1;
  }
  return parts;
}

}  // namespace divcam::capture
