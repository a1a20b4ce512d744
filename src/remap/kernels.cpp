#include "kernels.hpp"

#include <algorithm>
#include <cstring>
#include <vector>
#include <opencv2/core/hal/intrin.hpp>

namespace divcam::remap::detail {
namespace {

constexpr int kBits = UndistortMap::kFractionBits;
constexpr std::int32_t kOne = UndistortMap::kOne;
constexpr std::uint8_t kNeutralChroma = 128;

bool inside(SourcePosition p, const Plane& s) {
  return static_cast<std::uint32_t>(p.x) <= static_cast<std::uint32_t>((s.width - 1) * kOne) &&
         static_cast<std::uint32_t>(p.y) <= static_cast<std::uint32_t>((s.height - 1) * kOne);
}

// The four taps of a bilinear sample at a valid position with `Bits` fractional bits.
// x0 stops at width-2 so that x0+1 stays inside the plane (at the last column fx is then
// one whole pixel).
struct Taps {
  std::size_t offset;  // of the top-left tap
  int fx;
  int fy;
};

template <int Bits>
Taps bilinear_taps(SourcePosition p, const Plane& s, int step) {
  const int x0 = std::min(p.x >> Bits, s.width - 2);
  const int y0 = std::min(p.y >> Bits, s.height - 2);
  return {static_cast<std::size_t>(y0) * s.stride + static_cast<std::size_t>(x0) * step,
          p.x - (x0 << Bits), p.y - (y0 << Bits)};
}

template <int Bits>
std::size_t nearest_offset(SourcePosition p, const Plane& s, int step) {
  constexpr int half = 1 << (Bits - 1);
  return static_cast<std::size_t>((p.y + half) >> Bits) * s.stride +
         static_cast<std::size_t>((p.x + half) >> Bits) * step;
}

// Bilinear interpolation the way the SIMD kernels compute it, in 16-bit steps (pmulhrsw
// in kernels_x86.cpp): the row results are halved to 2^(Bits-1) units of a level (below
// 2^15), and the vertical correction (bottom - top) fy is rounded to those units. Each
// rounding costs below 1/200 level. lerp_fine() is the result in those units, lerp() and
// lerp_rows() round it to a level.
template <int Bits>
int lerp_rows_fine(int top, int bottom, int fy) {
  return top + (((bottom - top) * fy + (1 << (Bits - 1))) >> Bits);
}

template <int Bits>
int lerp_rows(int top, int bottom, int fy) {
  return (lerp_rows_fine<Bits>(top, bottom, fy) + (1 << (Bits - 2))) >> (Bits - 1);
}

template <int Bits>
int lerp_fine(const std::uint8_t* p, std::size_t stride, int step, int fx, int fy) {
  const int a = p[0], b = p[step], c = p[stride], d = p[stride + step];
  const int top = ((a << Bits) + (b - a) * fx + 1) >> 1;
  const int bottom = ((c << Bits) + (d - c) * fx + 1) >> 1;
  return lerp_rows_fine<Bits>(top, bottom, fy);
}

template <int Bits>
std::uint8_t lerp(const std::uint8_t* p, std::size_t stride, int step, int fx, int fy) {
  return static_cast<std::uint8_t>((lerp_fine<Bits>(p, stride, step, fx, fy) + (1 << (Bits - 2))) >> (Bits - 1));
}

// A sample at p (Bits fractional bits), rounded to 8 bits.
template <int Bits, bool Nearest>
std::uint8_t sample(const Plane& s, int step, int channel, SourcePosition p) {
  if constexpr (Nearest) {
    return s.data[nearest_offset<Bits>(p, s, step) + channel];
  } else {
    const Taps t = bilinear_taps<Bits>(p, s, step);
    return lerp<Bits>(s.data + t.offset + channel, s.stride, step, t.fx, t.fy);
  }
}

// The same with kPreciseBits fractional bits of a level kept (for the fused conversion).
constexpr int kPreciseBits = 6;
static_assert(UndistortMap::kFractionBits - 1 > kPreciseBits);
template <int Bits, bool Nearest>
int sample_precise(const Plane& s, int step, int channel, SourcePosition p) {
  if constexpr (Nearest) {
    return s.data[nearest_offset<Bits>(p, s, step) + channel] << kPreciseBits;
  } else {
    const Taps t = bilinear_taps<Bits>(p, s, step);
    constexpr int shift = Bits - 1 - kPreciseBits;
    return (lerp_fine<Bits>(s.data + t.offset + channel, s.stride, step, t.fx, t.fy) + (1 << (shift - 1))) >> shift;
  }
}

// Chroma positions are in chroma pixels with the LUT's kBits fractional bits (1/256
// chroma px), rounded from the luma positions: the 16-bit arithmetic of the luma
// kernels then serves chroma too, at the same accuracy.
constexpr int kChromaBits = kBits;

// The YUYV chroma plane: sample m of a row holds U at byte 4m+1 and V at 4m+3, co-sited
// with luma pixel 2m, so luma position x is chroma position x/2 (rounded half up in
// fixed point; the row is the same). Clamped: the last luma column lies half a chroma
// sample past the last chroma sample.
Plane yuyv_chroma(const Plane& yuyv) { return {yuyv.data, yuyv.stride, yuyv.width / 2, yuyv.height}; }

SourcePosition clamp_chroma(const Plane& s, std::int32_t x, std::int32_t y) {
  return {std::clamp(x, 0, (s.width - 1) << kChromaBits), std::clamp(y, 0, (s.height - 1) << kChromaBits)};
}

SourcePosition yuyv_chroma_position(const Plane& chroma, SourcePosition luma) {
  return clamp_chroma(chroma, (luma.x + 1) >> 1, luma.y);
}

// OpenCV's BT.601 limited-range YUV -> RGB in 20-bit fixed point (modules/imgproc,
// color_yuv: ITUR_BT_601_*), so that the fused path matches cv::COLOR_YUV2BGR_YUYV.
constexpr int kShift = 20;
constexpr int kCY = 1220542, kCUB = 2116026, kCUG = -409993, kCVG = -852492, kCVR = 1673527;

std::uint8_t saturate(int v) { return static_cast<std::uint8_t>(std::clamp(v, 0, 255)); }

// c x for x with kPreciseBits fractional bits, in the 2^-kShift units of the
// coefficients, exact for whole levels and in 32 bits: c (x >> 6) + (c (x & 63)) >> 6
// (kernels_x86.cpp computes the same in 32-bit lanes).
int scaled(int c, int x) {
  return c * (x >> kPreciseBits) + ((c * (x & ((1 << kPreciseBits) - 1))) >> kPreciseBits);
}

// From Y, U, V with kPreciseBits fractional bits; for whole levels this is exactly
// OpenCV's formula.
void yuv_to_bgr(int y, int u, int v, std::uint8_t* bgr) {
  const int luma = scaled(kCY, std::max(0, y - (16 << kPreciseBits))) + (1 << (kShift - 1));
  u -= 128 << kPreciseBits;
  v -= 128 << kPreciseBits;
  bgr[0] = saturate((luma + scaled(kCUB, u)) >> kShift);
  bgr[1] = saturate((luma + scaled(kCVG, v) + scaled(kCUG, u)) >> kShift);
  bgr[2] = saturate((luma + scaled(kCVR, v)) >> kShift);
}

#if CV_SIMD128
// Bilinear single-channel rows (GREY, the Y of YUYV), eight pixels per step with
// OpenCV's universal intrinsics (SSE2 on any x86-64, NEON on aarch64), with the same
// rounding as lerp(). Positions stay interleaved (x, y): every step up to the taps is
// lane-wise, the offset y0 * stride + x0 * Step and the weights come from 16-bit packs
// (v_dotprod), and the byte pairs are gathered through 64-bit scalars. Returns the
// number of pixels done (0 when the stride does not fit 16 bits); the caller finishes.
template <int Step>
std::uint64_t load_pair(const std::uint8_t* p) {
  if constexpr (Step == 1) {
    std::uint16_t pair;
    std::memcpy(&pair, p, sizeof pair);
    return pair;
  } else {
    std::uint32_t quad;  // Y0 U Y1 V: the luma of two neighbours
    std::memcpy(&quad, p, sizeof quad);
    return (quad & 0xFF) | ((quad >> 8) & 0xFF00);
  }
}

template <int Step>
std::uint64_t gather_pairs(const std::uint8_t* s, const int* offsets) {
  return load_pair<Step>(s + offsets[0]) | (load_pair<Step>(s + offsets[1]) << 16) |
         (load_pair<Step>(s + offsets[2]) << 32) | (load_pair<Step>(s + offsets[3]) << 48);
}

struct Lanes {
  cv::v_int32x4 offset;
  cv::v_int16x8 wx;  // (1 - fx, fx) pairs
  cv::v_int16x8 wy;  // (1 - fy, fy) pairs
  cv::v_int32x4 valid;
};

// Four pixels: positions p[0..3].
template <int Step>
[[gnu::always_inline]] inline Lanes lanes(const SourcePosition* p, const Plane& s) {
  using namespace cv;
  const unsigned mx = static_cast<unsigned>((s.width - 1) * kOne), my = static_cast<unsigned>((s.height - 1) * kOne);
  const v_uint32x4 max_xy(mx, my, mx, my);
  v_int32x4 xy[2], taps[2], fraction[2], valid[2];
  for (int k = 0; k < 2; ++k) {
    xy[k] = v_load(reinterpret_cast<const int*>(p + 2 * k));
    valid[k] = v_reinterpret_as_s32(v_reinterpret_as_u32(xy[k]) <= max_xy);
    xy[k] &= valid[k];  // an invalid coordinate reads row or column 0; the fill replaces it
    // At the last column (row) the taps move one pixel left (up) with weight 1 on the
    // right (bottom) one, as in bilinear_taps().
    taps[k] = (xy[k] + (xy[k] == v_reinterpret_as_s32(max_xy))) >> kBits;
    fraction[k] = xy[k] - (taps[k] << kBits);
  }
  const v_int32x4 per_lane = v_setall_s32(Step | static_cast<int>(s.stride) << 16);
  const v_int32x4 f = v_reinterpret_as_s32(v_pack(fraction[0], fraction[1]));  // fx | fy << 16
  const v_int32x4 one = v_setall_s32(kOne), low = v_setall_s32(0xFFFF);
  const v_int32x4 fy = v_reinterpret_as_s32(v_reinterpret_as_u32(f) >> 16);
  return {v_dotprod(v_pack(taps[0], taps[1]), v_reinterpret_as_s16(per_lane)),
          v_reinterpret_as_s16((f << 16) | ((one - f) & low)),
          v_reinterpret_as_s16((f & ~low) | (one - fy)),
          v_reinterpret_as_s32(v_pack(valid[0], valid[1])) == v_setall_s32(-1)};
}

// lerp_rows() on four lanes; fy from the (1 - fy, fy) pairs.
inline cv::v_int32x4 lerp_rows(const cv::v_int32x4& top, const cv::v_int32x4& bottom, const cv::v_int16x8& wy) {
  using namespace cv;
  const v_int32x4 fy = v_reinterpret_as_s32(wy) >> 16;
  return (top + (((bottom - top) * fy + v_setall_s32(1 << (kBits - 1))) >> kBits) + v_setall_s32(1 << (kBits - 2))) >>
         (kBits - 1);
}

template <int Step>
int remap_row_single_simd(const Plane& src, const RowArgs& row) {
  using namespace cv;
  if (src.stride > 32767) return 0;
  const std::uint8_t* s0 = src.data;
  const std::uint8_t* s1 = src.data + src.stride;
  const v_int32x4 halve = v_setall_s32(1);
  alignas(16) int offsets[8];
  int i = 0;
  for (; i + 8 <= row.count; i += 8) {
    const Lanes a = lanes<Step>(row.positions + i, src), b = lanes<Step>(row.positions + i + 4, src);
    v_store_aligned(offsets, a.offset);
    v_store_aligned(offsets + 4, b.offset);
    prefetch(s0 + offsets[0], row.prefetch);
    const v_uint64x2 top(gather_pairs<Step>(s0, offsets), gather_pairs<Step>(s0, offsets + 4));
    const v_uint64x2 bottom(gather_pairs<Step>(s1, offsets), gather_pairs<Step>(s1, offsets + 4));
    v_uint16x8 top_lo, top_hi, bottom_lo, bottom_hi;  // (a, b) pairs as 16-bit lanes
    v_expand(v_reinterpret_as_u8(top), top_lo, top_hi);
    v_expand(v_reinterpret_as_u8(bottom), bottom_lo, bottom_hi);
    const auto vertical = [&](const v_uint16x8& t, const v_uint16x8& u, const Lanes& l) {
      const v_int32x4 rt = (v_dotprod(v_reinterpret_as_s16(t), l.wx) + halve) >> 1;
      const v_int32x4 ru = (v_dotprod(v_reinterpret_as_s16(u), l.wx) + halve) >> 1;
      return lerp_rows(rt, ru, l.wy);
    };
    const v_int16x8 value = v_pack(vertical(top_lo, bottom_lo, a), vertical(top_hi, bottom_hi, b));
    const v_int16x8 valid = v_pack(a.valid, b.valid);
    const v_uint8x16 out = v_select(v_reinterpret_as_u8(v_pack(valid, valid)), v_pack_u(value, value),
                                    v_setall_u8(row.fill));
    v_store_low(row.dst + i, out);
  }
  return i;
}

// Bilinear BGR24 rows: per pixel the six bytes of the top and the bottom tap pair are
// gathered, zipped into (left, right) 16-bit pairs per channel and interpolated with
// the same multiply-adds (and rounding) as the single-channel kernel. Results are stored
// four bytes at a time, so the row's last pixel is left to the caller.
std::uint64_t load_bgr_pair(const std::uint8_t* p) {
  std::uint32_t low;  // two loads: a 6-byte memcpy would go through the stack
  std::uint16_t high;
  std::memcpy(&low, p, 4);
  std::memcpy(&high, p + 4, 2);
  return low | std::uint64_t{high} << 32;
}

template <int Pixel>
[[gnu::always_inline]] inline void bgr_pixel(const std::uint8_t* s0, const std::uint8_t* s1, const int* offsets,
                                             const Lanes& l, std::uint8_t fill, std::uint8_t* out) {
  using namespace cv;
  const v_int32x4 halve = v_setall_s32(1);
  const v_uint64x2 both(load_bgr_pair(s0 + offsets[Pixel]), load_bgr_pair(s1 + offsets[Pixel]));
  v_uint16x8 top, bottom;  // b0 g0 r0 b1 g1 r1 0 0
  v_expand(v_reinterpret_as_u8(both), top, bottom);
  v_uint16x8 top_pairs, bottom_pairs, unused;  // b0 b1 g0 g1 r0 r1 ..
  v_zip(top, v_rotate_right<3>(top), top_pairs, unused);
  v_zip(bottom, v_rotate_right<3>(bottom), bottom_pairs, unused);
  const v_int16x8 wx = v_reinterpret_as_s16(v_broadcast_element<Pixel>(v_reinterpret_as_s32(l.wx)));
  const v_int16x8 wy = v_reinterpret_as_s16(v_broadcast_element<Pixel>(v_reinterpret_as_s32(l.wy)));
  const v_int32x4 rt = (v_dotprod(v_reinterpret_as_s16(top_pairs), wx) + halve) >> 1;
  const v_int32x4 rb = (v_dotprod(v_reinterpret_as_s16(bottom_pairs), wx) + halve) >> 1;
  const v_int32x4 bgr = lerp_rows(rt, rb, wy);
  const v_int16x8 packed = v_pack(bgr, bgr);
  const std::uint32_t value = v_extract_n<0>(v_reinterpret_as_u32(v_pack_u(packed, packed)));
  const std::uint32_t filled = fill * 0x01010101u;
  const std::uint32_t result = v_extract_n<Pixel>(l.valid) ? value : filled;
  std::memcpy(out, &result, 4);
}

int remap_row_bgr_simd(const Plane& src, const RowArgs& row) {
  if (src.stride > 32767) return 0;
  const std::uint8_t* s0 = src.data;
  const std::uint8_t* s1 = src.data + src.stride;
  alignas(16) int offsets[4];
  int i = 0;
  for (; i + 5 <= row.count; i += 4) {  // + 1: the 4-byte store of pixel i+3 spills into i+4
    const Lanes l = lanes<3>(row.positions + i, src);
    cv::v_store_aligned(offsets, l.offset);
    prefetch(s0 + offsets[0], row.prefetch);
    std::uint8_t* out = row.dst + 3 * i;
    bgr_pixel<0>(s0, s1, offsets, l, row.fill, out);
    bgr_pixel<1>(s0, s1, offsets, l, row.fill, out + 3);
    bgr_pixel<2>(s0, s1, offsets, l, row.fill, out + 6);
    bgr_pixel<3>(s0, s1, offsets, l, row.fill, out + 9);
  }
  return i;
}
#endif

}  // namespace

template <int Channels, int Step, bool Nearest>
void remap_row_packed(const Plane& src, const RowArgs& row) {
  int start = 0;
#if CV_SIMD128
  if constexpr (Channels == 1 && !Nearest) start = remap_row_single_simd<Step>(src, row);
  if constexpr (Channels == 3 && !Nearest) start = remap_row_bgr_simd(src, row);
#endif
  std::uint8_t* out = row.dst + start * Channels;
  for (int i = start; i < row.count; ++i, out += Channels) {
    const SourcePosition p = row.positions[i];
    if (!inside(p, src)) {
      for (int c = 0; c < Channels; ++c) out[c] = row.fill;
      continue;
    }
    if constexpr (Nearest) {
      const std::uint8_t* s = src.data + nearest_offset<kBits>(p, src, Step);
      for (int c = 0; c < Channels; ++c) out[c] = s[c];
    } else {
      const Taps t = bilinear_taps<kBits>(p, src, Step);
      for (int c = 0; c < Channels; ++c)
        out[c] = lerp<kBits>(src.data + t.offset + c, src.stride, Step, t.fx, t.fy);
    }
  }
}

template <bool Nearest>
void remap_row_yuyv(const Plane& src, const RowArgs& row) {
  const Plane chroma = yuyv_chroma(src);
  // The luma row through the (vectorised) YUYV -> GREY kernel, then interleaved.
  thread_local std::vector<std::uint8_t> luma;
  if (luma.size() < static_cast<std::size_t>(row.count)) luma.resize(static_cast<std::size_t>(row.count));
  remap_row_packed<1, 2, Nearest>(src, {row.positions, row.count, luma.data(), row.fill, row.prefetch});
  std::uint8_t* out = row.dst;
  for (int i = 0; i < row.count; i += 2, out += 4) {
    const SourcePosition even = row.positions[i], odd = row.positions[i + 1];
    out[0] = luma[i];
    out[2] = luma[i + 1];
    // The pair's chroma is sited at its even pixel; fall back to the odd one at the edge
    // of the valid region.
    const SourcePosition* siting = inside(even, src) ? &even : inside(odd, src) ? &odd : nullptr;
    if (siting == nullptr) {
      out[1] = out[3] = kNeutralChroma;
      continue;
    }
    const SourcePosition c = yuyv_chroma_position(chroma, *siting);
    out[1] = sample<kChromaBits, Nearest>(chroma, 4, 1, c);
    out[3] = sample<kChromaBits, Nearest>(chroma, 4, 3, c);
  }
}

template <bool Nearest>
void remap_row_yuyv_to_bgr(const Plane& src, const RowArgs& row) {
  const Plane chroma = yuyv_chroma(src);
  std::uint8_t* out = row.dst;
  for (int i = 0; i < row.count; ++i, out += 3) {
    const SourcePosition p = row.positions[i];
    if (!inside(p, src)) {
      out[0] = out[1] = out[2] = row.fill;
      continue;
    }
    const SourcePosition c = yuyv_chroma_position(chroma, p);
    yuv_to_bgr(sample_precise<kBits, Nearest>(src, 2, 0, p), sample_precise<kChromaBits, Nearest>(chroma, 4, 1, c),
               sample_precise<kChromaBits, Nearest>(chroma, 4, 3, c), out);
  }
}

template <bool Nearest>
void remap_row_nv12_chroma(const Plane& uv, const RowArgs& top, const SourcePosition* bottom) {
  // NV12 chroma sample (m, n) sits at luma (2m, 2n + 1/2): output chroma (i, j) takes the
  // mean of the positions of luma (2i, 2j) and (2i, 2j+1) (exact to second order in the
  // map's curvature) and moves to chroma coordinates (x/2, (y - 1/2)/2).
  const Plane luma{nullptr, 0, 2 * uv.width, 2 * uv.height};
  std::uint8_t* out = top.dst;
  for (int i = 0; i < top.count / 2; ++i, out += 2) {
    const SourcePosition a = top.positions[2 * i], b = bottom[2 * i];
    if (!inside(a, luma) || !inside(b, luma)) {
      out[0] = out[1] = kNeutralChroma;
      continue;
    }
    // In chroma units (rounded half up): x/2 of the mean luma x, (y - 1/2)/2 of the mean
    // luma y.
    const SourcePosition c = clamp_chroma(uv, (a.x + b.x + 2) >> 2, (a.y + b.y - kOne + 2) >> 2);
    out[0] = sample<kChromaBits, Nearest>(uv, 2, 0, c);
    out[1] = sample<kChromaBits, Nearest>(uv, 2, 1, c);
  }
}

#define DIVCAM_REMAP_INSTANTIATE(N)                                                   \
  template void remap_row_packed<1, 1, N>(const Plane&, const RowArgs&);              \
  template void remap_row_packed<1, 2, N>(const Plane&, const RowArgs&);              \
  template void remap_row_packed<3, 3, N>(const Plane&, const RowArgs&);              \
  template void remap_row_yuyv<N>(const Plane&, const RowArgs&);                      \
  template void remap_row_yuyv_to_bgr<N>(const Plane&, const RowArgs&);               \
  template void remap_row_nv12_chroma<N>(const Plane&, const RowArgs&, const SourcePosition*);
DIVCAM_REMAP_INSTANTIATE(false)
DIVCAM_REMAP_INSTANTIATE(true)
#undef DIVCAM_REMAP_INSTANTIATE

#if !defined(__x86_64__) && !defined(__aarch64__)
// The block kernels exist for x86-64 (kernels_x86.cpp) and aarch64 (kernels_neon.cpp);
// elsewhere every choice runs the portable kernels.
StoredRowKernel accelerated_bilinear(image::PixelFormat, image::PixelFormat, Kernels) { return nullptr; }
Nv12ChromaKernel accelerated_nv12_chroma(Kernels) { return nullptr; }
#endif

}  // namespace divcam::remap::detail
