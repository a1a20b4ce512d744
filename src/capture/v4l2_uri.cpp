#include <charconv>

#include "divcam/capture/v4l2_source.hpp"
#include "divcam/core/error.hpp"

namespace divcam::capture {
namespace {

template <typename T>
T parse_number(const std::string& uri, const std::string& key, const std::string& text) {
  T value{};
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc{} || end != text.data() + text.size())
    throw Error("'" + uri + "': " + key + " must be a number, got '" + text + "'");
  return value;
}

void parse_size(const std::string& uri, const std::string& text, V4l2Options& options) {
  const auto x = text.find('x');
  if (x == std::string::npos) throw Error("'" + uri + "': size must be WxH, got '" + text + "'");
  options.width = parse_number<int>(uri, "size", text.substr(0, x));
  options.height = parse_number<int>(uri, "size", text.substr(x + 1));
  if (options.width <= 0 || options.height <= 0)
    throw Error("'" + uri + "': size must be positive, got '" + text + "'");
}

void parse_option(const std::string& uri, const std::string& key, const std::string& value,
                  V4l2Options& options) {
  if (key == "format") {
    options.format = image::parse_pixel_format(value);
    if (!options.format)
      throw Error("'" + uri + "': unknown format '" + value +
                  "'; allowed are GREY, YUYV, UYVY, NV12, YUV420, BGR24, MJPEG");
  } else if (key == "size") {
    parse_size(uri, value, options);
  } else if (key == "fps") {
    options.fps = parse_number<double>(uri, key, value);
    if (!(options.fps > 0.0)) throw Error("'" + uri + "': fps must be positive, got '" + value + "'");
  } else if (key == "buffers") {
    options.buffer_count = parse_number<unsigned>(uri, key, value);
    if (options.buffer_count == 0 || options.buffer_count > 32)
      throw Error("'" + uri + "': buffers must be 1 to 32, got '" + value + "'");
  } else if (key == "raw") {
    options.decode_mjpeg = parse_number<int>(uri, key, value) == 0;
  } else if (key.starts_with("ctrl.") && key.size() > 5) {
    options.controls[key.substr(5)] = parse_number<std::int64_t>(uri, key, value);
  } else {
    throw Error("'" + uri + "': unknown option '" + key +
                "'; allowed are format, size, fps, buffers, raw and ctrl.NAME");
  }
}

}  // namespace

V4l2Options parse_v4l2_uri(const std::string& uri) {
  constexpr std::string_view scheme = "v4l2:";
  if (!uri.starts_with(scheme)) throw Error("'" + uri + "' is not a v4l2: URI");
  const auto query = uri.find('?');
  std::string target = uri.substr(scheme.size(), query == std::string::npos ? std::string::npos
                                                                            : query - scheme.size());
  if (target.starts_with("by-id:")) target = "/dev/v4l/by-id/" + target.substr(6);
  if (target.empty() || target.back() == '/')
    throw Error("'" + uri + "' names no device; use v4l2:/dev/videoN or v4l2:by-id:NAME");
  V4l2Options options;
  options.path = target;
  if (query == std::string::npos) return options;
  std::size_t begin = query + 1;
  while (begin <= uri.size()) {
    const auto end = std::min(uri.find('&', begin), uri.size());
    const std::string item = uri.substr(begin, end - begin);
    const auto equals = item.find('=');
    if (equals == std::string::npos || equals == 0)
      throw Error("'" + uri + "': options are key=value, got '" + item + "'");
    parse_option(uri, item.substr(0, equals), item.substr(equals + 1), options);
    begin = end + 1;
  }
  return options;
}

}  // namespace divcam::capture
