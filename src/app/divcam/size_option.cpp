#include "size_option.hpp"

#include <cstdio>

#include "divcam/core/error.hpp"

namespace divcam::cli {

std::pair<int, int> parse_size(const std::string& text) {
  int width = 0, height = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%dx%d%c", &width, &height, &tail) != 2 || width <= 0 ||
      height <= 0 || width > 16384 || height > 16384) {
    throw Error("size must be WxH with positive integers up to 16384 (e.g. 1280x720), got '" +
                text + "'");
  }
  return {width, height};
}

}  // namespace divcam::cli
