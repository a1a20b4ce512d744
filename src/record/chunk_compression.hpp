// Decompression of MCAP chunk records: "zstd" (a Zstandard frame, libzstd) and "lz4" (an
// LZ4 frame, liblz4), the two compressions the MCAP spec names.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace divcam::record {

// True for the compressions decompress_chunk reads.
bool is_supported_compression(std::string_view compression);

// Decompresses `compressed` into `out` (resized to `uncompressed_size`). Throws
// wire::Malformed when the bytes do not decode, or decode to another size than the chunk
// states.
void decompress_chunk(std::string_view compression, std::span<const std::uint8_t> compressed,
                      std::uint64_t uncompressed_size, std::vector<std::uint8_t>& out);

}  // namespace divcam::record
