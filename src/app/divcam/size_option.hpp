#pragma once

#include <string>
#include <utility>

namespace divcam::cli {

// Parses "WxH" (e.g. "1280x720"); throws divcam::Error naming the text otherwise.
std::pair<int, int> parse_size(const std::string& text);

}  // namespace divcam::cli
