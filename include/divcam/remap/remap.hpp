// The remap kernels: source frame + UndistortMap -> output pixels in a caller-provided
// buffer with any stride (e.g. a shared-memory slot).
//
// Conversions (source -> output): GREY -> GREY, BGR24 -> BGR24, YUYV -> YUYV,
// YUYV -> GREY and YUYV -> BGR24 fused (one pass, no intermediate image), NV12 -> NV12.
// Chroma siting follows V4L2: YUYV chroma is co-sited with the even pixel of each pair;
// NV12 chroma is co-sited horizontally and centered between its two rows (MPEG-2). A
// chroma sample of the output is taken at the source position of its siting point.
// YUYV -> BGR24 converts with OpenCV's BT.601 limited-range fixed-point formula
// (the one of cv::COLOR_YUV2BGR_YUYV) after interpolating Y, U and V.
//
// Output rows are independent: the result is the same for every thread count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "divcam/image/frame.hpp"
#include "divcam/remap/thread_pool.hpp"
#include "divcam/remap/undistort_map.hpp"

namespace divcam::remap {

enum class Interpolation { bilinear, nearest };

// Which bilinear kernels run: the fastest this CPU has (x86-64: AVX-512 with VBMI, else
// AVX2, else the portable ones; aarch64: NEON), at most AVX2, the NEON ones, or the
// portable (universal-intrinsics) ones. A choice this CPU lacks (avx2 on aarch64, neon
// on x86-64) runs the portable kernels. All give the same output bit for bit; the choice
// exists for tests and benchmarks.
enum class Kernels { fastest, avx2, neon, portable };

struct RemapOptions {
  Interpolation interpolation = Interpolation::bilinear;
  // Row bands shared by the calling thread and the pool's workers; nullptr: the calling
  // thread alone.
  ThreadPool* pool = nullptr;
  // Written where the map is invalid: the grey level (GREY, and B = G = R for BGR24);
  // for YUV outputs the luma, with neutral chroma 128.
  std::uint8_t fill = 0;
  Kernels kernels = Kernels::fastest;
};

// A writable image: plane 0 at `data` with `stride` bytes per row; for NV12 the UV plane
// follows at data + stride * height with the same stride (image::frame_bytes).
struct OutputImage {
  image::PixelFormat format = image::PixelFormat::GREY;
  std::span<std::uint8_t> data;
  std::size_t stride = 0;
};

// True when remap() supports `source` -> `output`.
bool supported(image::PixelFormat source, image::PixelFormat output);
// The formats remap() writes, each once, in the order of its conversions (GREY, BGR24,
// YUYV, NV12).
std::vector<image::PixelFormat> output_formats();

// Throws divcam::Error when the conversion is unsupported, when the source frame does
// not match the map's source size or holds too few bytes, or when the output buffer is
// too small for the map's output size.
void remap(const UndistortMap& map, const image::FrameView& source, const OutputImage& output,
           const RemapOptions& options = {});

// Into an owning frame (resized to the map's output size).
void remap(const UndistortMap& map, const image::FrameView& source, image::PixelFormat format,
           image::Frame& output, const RemapOptions& options = {});

}  // namespace divcam::remap
