// Feeds arbitrary bytes to divcamd's config reader as a config file. It must return a
// config or throw divcam::Error (anything else escapes and is a finding); a config it
// returns holds values within the ranges the pipeline relies on.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "divcam/core/error.hpp"
#include "divcam/daemon/config.hpp"
#include "input_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const InputFile file(data, size);
  try {
    const auto config = divcam::daemon::load_config(file.path());
    if (config.publish.slots < 2) __builtin_trap();  // the segment needs two slots
    if ((config.publish.mode & ~0777u) != 0) __builtin_trap();
    if (config.http.port < 0 || config.http.port > 65535) __builtin_trap();
  } catch (const divcam::Error&) {
  }
  return 0;
}
