// Feeds arbitrary bytes to the raw-frame message decoder, then reads every byte of every
// plane row through the decoded view, as the image conversions do: a view the decoder
// accepts must never reach past the message.
#include <cstddef>
#include <cstdint>

#include "divcam/core/error.hpp"
#include "divcam/record/frame_message.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto message = divcam::record::decode_frame_message({data, size});
    const auto& view = message.view;
    if (divcam::image::is_compressed(view.format)) return 0;
    const std::size_t row_bytes = divcam::image::min_stride(view.format, view.width);
    const std::size_t rows = divcam::image::frame_bytes(view.format, view.width, view.height, view.stride) / view.stride;
    volatile std::uint8_t sum = 0;
    for (std::size_t y = 0; y < rows; ++y) {
      const std::uint8_t* row = view.data.data() + y * view.stride;
      // Chroma rows of YUV420 are half as long; reading row_bytes of plane 0's length
      // is the stricter check for all but the last row of the buffer.
      const std::size_t n = y + 1 == rows ? view.data.size() - y * view.stride : row_bytes;
      for (std::size_t x = 0; x < n; ++x) sum = static_cast<std::uint8_t>(sum + row[x]);
    }
  } catch (const divcam::Error&) {
  }
  return 0;
}
