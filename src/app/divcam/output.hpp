// How commands talk to the user: results on stdout (one JSON object per line with
// --json), progress and diagnostics on stderr.
#pragma once

#include <iostream>
#include <nlohmann/json.hpp>

namespace divcam::cli {

inline void print_json_line(const nlohmann::json& object) {
  std::cout << object.dump() << '\n' << std::flush;
}

}  // namespace divcam::cli
