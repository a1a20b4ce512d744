// Feeds arbitrary bytes to the recording reader the way replay and `divcam info` use it:
// open (magic, Header, footer, summary), read every indexed Metadata record, scan every
// frame, rewind and scan again. Only divcam::Error may escape the reader; any other
// exception, crash, leak or undefined behaviour is a bug.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "divcam/core/error.hpp"
#include "divcam/record/recording.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    divcam::record::RecordingReader reader(std::vector<std::uint8_t>(data, data + size), "fuzz.mcap");
    auto& mcap = reader.mcap();
    if (mcap.summary())
      for (const auto& index : mcap.summary()->metadata_indexes) mcap.read_metadata(index);
    divcam::image::Frame frame;
    for (int pass = 0; pass < 2; ++pass) {
      while (reader.next_frame(frame)) {
      }
      reader.rewind();
    }
  } catch (const divcam::Error&) {
  }
  return 0;
}
