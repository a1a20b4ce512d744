// Feeds arbitrary bytes to the consumers' shared-memory header validation as the header
// of an object of arbitrary size (the first 8 bytes; fstat's st_size is below 2^63). A
// header it accepts must put every slot, with its whole pixel capacity, inside the object,
// and the frames of a known uncompressed format inside the pixel capacity: the readers
// copy from there without further checks.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "divcam/image/pixel_format.hpp"
#include "segment.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace shm = divcam::shm::detail;
  if (size < sizeof(std::uint64_t)) return 0;
  std::uint64_t object_size = 0;
  std::memcpy(&object_size, data, sizeof object_size);
  object_size &= ~(std::uint64_t{1} << 63);
  divcam_shm_header h{};
  std::memcpy(&h, data + sizeof object_size, std::min(size - sizeof object_size, sizeof h));
  if (!shm::check_header(h, object_size).empty()) return 0;

  const shm::Layout l = shm::layout_of(h);
  using Wide = unsigned __int128;  // the bounds below cannot wrap
  // slot_at() puts every sequence into slot 0 to slot_count - 1; the last one ends here.
  const Wide slot_end = Wide{l.slots_offset} + Wide{l.slot_count - 1} * l.slot_size +
                        DIVCAM_SHM_SLOT_HEADER_SIZE + l.pixel_capacity;
  if (l.slot_count < 2 || l.slots_offset < sizeof h || slot_end > object_size ||
      Wide{DIVCAM_SHM_SLOT_HEADER_SIZE} + l.pixel_capacity > l.slot_size)
    __builtin_trap();
  const auto format = divcam::image::from_fourcc(h.fourcc);
  if (format && !divcam::image::is_compressed(*format) &&
      divcam::image::frame_bytes(*format, static_cast<int>(h.width), static_cast<int>(h.height),
                                 h.stride) > l.pixel_capacity)
    __builtin_trap();
  return 0;
}
