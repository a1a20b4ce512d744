#include "chunk_compression.hpp"

#include <lz4frame.h>
#include <zstd.h>

#include <memory>
#include <string>

#include "wire.hpp"

namespace divcam::record {
namespace {

[[noreturn]] void fail(std::string_view compression, const std::string& what) {
  throw wire::Malformed("its " + std::string(compression) + " data " + what);
}

// Both check the size the chunk states before allocating it, against what the frame
// itself states (zstd) or can hold at most (an LZ4 sequence expands at most 255-fold).
void decompress_zstd(std::span<const std::uint8_t> in, std::uint64_t size, std::vector<std::uint8_t>& out) {
  const auto stated = ZSTD_getFrameContentSize(in.data(), in.size());
  if (stated == ZSTD_CONTENTSIZE_ERROR) fail("zstd", "is not a Zstandard frame");
  if (stated != ZSTD_CONTENTSIZE_UNKNOWN && stated != size)
    fail("zstd", "holds " + std::to_string(stated) + " bytes, not the " + std::to_string(size) + " the chunk states");
  out.resize(static_cast<std::size_t>(size));
  const std::size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
  if (ZSTD_isError(n)) fail("zstd", std::string("does not decode: ") + ZSTD_getErrorName(n));
  if (n != out.size())
    fail("zstd", "decodes to " + std::to_string(n) + " bytes, not the " + std::to_string(out.size()) +
                     " the chunk states");
}

void decompress_lz4(std::span<const std::uint8_t> in, std::uint64_t size, std::vector<std::uint8_t>& out) {
  if (size > 255 * std::uint64_t{in.size()} + 1024)
    fail("lz4", "of " + std::to_string(in.size()) + " bytes cannot hold the " + std::to_string(size) +
                    " bytes the chunk states");
  out.resize(static_cast<std::size_t>(size));
  LZ4F_dctx* raw = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION))) fail("lz4", "cannot be decoded (no memory)");
  const std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> context(raw,
                                                                                      LZ4F_freeDecompressionContext);
  std::size_t read = 0, written = 0;
  for (;;) {
    std::size_t in_size = in.size() - read;
    std::size_t out_size = out.size() - written;
    const std::size_t hint = LZ4F_decompress(context.get(), out.data() + written, &out_size, in.data() + read,
                                             &in_size, nullptr);
    if (LZ4F_isError(hint)) fail("lz4", std::string("does not decode: ") + LZ4F_getErrorName(hint));
    read += in_size;
    written += out_size;
    if (hint == 0) break;  // the frame is complete
    if (in_size == 0 && out_size == 0)
      fail("lz4", written == out.size()
                      ? "holds more than the " + std::to_string(out.size()) + " bytes the chunk states"
                      : "ends before its frame does");
  }
  if (written != out.size())
    fail("lz4", "decodes to " + std::to_string(written) + " bytes, not the " + std::to_string(out.size()) +
                    " the chunk states");
}

}  // namespace

bool is_supported_compression(std::string_view compression) { return compression == "zstd" || compression == "lz4"; }

void decompress_chunk(std::string_view compression, std::span<const std::uint8_t> compressed,
                      std::uint64_t uncompressed_size, std::vector<std::uint8_t>& out) {
  if (compression == "zstd")
    decompress_zstd(compressed, uncompressed_size, out);
  else
    decompress_lz4(compressed, uncompressed_size, out);
}

}  // namespace divcam::record
