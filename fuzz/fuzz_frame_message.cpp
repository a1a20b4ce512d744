// Feeds arbitrary bytes to each frame message decoder (divcam.RawFrame, foxglove.RawImage,
// foxglove.CompressedImage, the CDR of sensor_msgs/msg/Image and CompressedImage), then reads every byte of every plane row through the
// decoded view, as the image conversions do: a view a decoder accepts must never reach
// past the message.
#include <cstddef>
#include <cstdint>

#include "divcam/core/error.hpp"
#include "divcam/record/recording.hpp"

namespace {

void read_every_row(const divcam::image::FrameView& view) {
  if (divcam::image::is_compressed(view.format)) return;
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
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using divcam::record::FrameSchema;
  // As divcam writes a CompressedImage channel: the size of a JPEG without a frame header.
  const divcam::record::Channel channel{
      0, 1, "/divcam/frames/compressed", "protobuf", {{"width", "6"}, {"height", "4"}}};
  for (const auto schema : {FrameSchema::raw_frame, FrameSchema::raw_image, FrameSchema::compressed_image,
                            FrameSchema::ros2_image, FrameSchema::ros2_compressed_image}) {
    try {
      read_every_row(divcam::record::decode_frame(schema, {data, size}, channel).view);
    } catch (const divcam::Error&) {
    }
  }
  return 0;
}
