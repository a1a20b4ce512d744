// Feeds arbitrary bytes to the HTTP endpoint's request-head parser. It never throws; it
// answers 200 only for GET or HEAD of an absolute path without a body, and otherwise
// one of the refusals the endpoint sends.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "divcam/daemon/http_endpoint.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view head(reinterpret_cast<const char*>(data), size);
  const auto r = divcam::daemon::parse_http_request(head);
  switch (r.status) {
    case 200:
      if (r.path.empty() || r.path.front() != '/' || r.path.find_first_of("? \n") != std::string::npos ||
          head.find(r.path) == std::string_view::npos ||
          !(head.starts_with("GET ") || (r.head && head.starts_with("HEAD "))))
        __builtin_trap();
      break;
    case 400:
    case 405:
    case 413:
    case 505:
      break;
    default:
      __builtin_trap();
  }
  return 0;
}
