// Row kernels of the remap (internal). Each fills one output row from the positions
// UndistortMap::row() gives for it.
#pragma once

#include <cstddef>
#include <cstdint>

#include "divcam/image/pixel_format.hpp"
#include "divcam/remap/remap.hpp"
#include "divcam/remap/undistort_map.hpp"

namespace divcam::remap::detail {

// One source plane: `width` x `height` samples of `step` bytes, `stride` bytes per row.
struct Plane {
  const std::uint8_t* data;
  std::size_t stride;
  int width;
  int height;
};

struct RowArgs {
  const SourcePosition* positions;
  int count;  // output pixels
  std::uint8_t* dst;
  std::uint8_t fill;
  // Bytes from a tap to the source data the next row in the same half of the image will
  // read (its taps lie about one source row further out): prefetched ahead, as the
  // curved path of a row through the source defeats the hardware prefetcher.
  std::ptrdiff_t prefetch = 0;
};

// A hint only: prefetches never fault, and the address is formed without pointer
// arithmetic outside the source.
inline void prefetch(const std::uint8_t* p, std::ptrdiff_t delta) {
  __builtin_prefetch(reinterpret_cast<const void*>(reinterpret_cast<std::uintptr_t>(p) + delta));
}

using RowKernel = void (*)(const Plane& src, const RowArgs& row);

// GREY -> GREY (Channels 1, Step 1), YUYV -> GREY (1, 2), BGR24 -> BGR24 (3, 3).
template <int Channels, int Step, bool Nearest>
void remap_row_packed(const Plane& src, const RowArgs& row);
// YUYV -> YUYV; count is even.
template <bool Nearest>
void remap_row_yuyv(const Plane& src, const RowArgs& row);
// YUYV -> BGR24 fused.
template <bool Nearest>
void remap_row_yuyv_to_bgr(const Plane& src, const RowArgs& row);
// One NV12 UV row (count/2 samples) from the positions of its two luma rows.
template <bool Nearest>
void remap_row_nv12_chroma(const Plane& uv, const RowArgs& top, const SourcePosition* bottom);

// The accelerated kernels read the map's stored row and mirror it in registers (no
// materialised row of positions).
struct StoredRowArgs {
  StoredRow row;
  std::uint8_t* dst;
  std::uint8_t fill;
  std::ptrdiff_t prefetch = 0;  // as in RowArgs
};
using StoredRowKernel = void (*)(const Plane& src, const StoredRowArgs& row);

// A faster bilinear kernel for this CPU within `kernels`, bit-identical to the portable
// one (kernels_x86.cpp on x86-64, kernels_neon.cpp on aarch64); nullptr where there is none.
StoredRowKernel accelerated_bilinear(image::PixelFormat source, image::PixelFormat output, Kernels kernels);

// One NV12 UV row (top.width / 2 samples) from the stored rows of its two luma rows.
using Nv12ChromaKernel = void (*)(const Plane& uv, const StoredRow& top, const StoredRow& bottom, std::uint8_t* dst,
                                  std::uint8_t fill);
Nv12ChromaKernel accelerated_nv12_chroma(Kernels kernels);

}  // namespace divcam::remap::detail
