// The option tail of a live-source URI, `SCHEME:TARGET?key=value&key=value`, shared by
// the V4L2 and libcamera backends (each knows its own keys).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "divcam/image/pixel_format.hpp"

namespace divcam::capture {

struct LiveUri {
  std::string target;  // between the scheme and '?'
  std::vector<std::pair<std::string, std::string>> options;  // in URI order
};

// Throws divcam::Error naming the URI when the scheme is missing or an option is not key=value.
LiveUri split_live_uri(const std::string& uri, std::string_view scheme);

// Value parsers for the common keys; errors name the URI and the key.
double parse_uri_number(const std::string& uri, const std::string& key, const std::string& value);
image::PixelFormat parse_uri_format(const std::string& uri, const std::string& value);
std::pair<int, int> parse_uri_size(const std::string& uri, const std::string& value);
unsigned parse_uri_buffers(const std::string& uri, const std::string& value);

}  // namespace divcam::capture
