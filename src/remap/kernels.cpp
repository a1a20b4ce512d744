#include "kernels.hpp"

#include <algorithm>

namespace divcam::remap::detail {
namespace {

constexpr int kBits = UndistortMap::kFractionBits;
constexpr std::int32_t kOne = UndistortMap::kOne;
constexpr std::int32_t kHalf = kOne / 2;
constexpr std::uint8_t kNeutralChroma = 128;

bool inside(SourcePosition p, const Plane& s) {
  return static_cast<std::uint32_t>(p.x) <= static_cast<std::uint32_t>((s.width - 1) * kOne) &&
         static_cast<std::uint32_t>(p.y) <= static_cast<std::uint32_t>((s.height - 1) * kOne);
}

// The four taps of a bilinear sample at a valid position. x0 stops at width-2 so that
// x0+1 stays inside the plane (at the last column fx is then kOne).
struct Taps {
  std::size_t offset;  // of the top-left tap
  int fx;
  int fy;
};

Taps bilinear_taps(SourcePosition p, const Plane& s, int step) {
  const int x0 = std::min(p.x >> kBits, s.width - 2);
  const int y0 = std::min(p.y >> kBits, s.height - 2);
  return {static_cast<std::size_t>(y0) * s.stride + static_cast<std::size_t>(x0) * step,
          p.x - x0 * kOne, p.y - y0 * kOne};
}

std::size_t nearest_offset(SourcePosition p, const Plane& s, int step) {
  return static_cast<std::size_t>((p.y + kHalf) >> kBits) * s.stride +
         static_cast<std::size_t>((p.x + kHalf) >> kBits) * step;
}

// Exact fixed-point bilinear interpolation of the taps, rounded: a*(1-fx) + b*fx per row,
// then the rows (every intermediate is exact in 32 bits: 255 * 2^14 < 2^31).
std::uint8_t lerp(const std::uint8_t* p, std::size_t stride, int step, int fx, int fy) {
  const int a = p[0], b = p[step], c = p[stride], d = p[stride + step];
  const int top = a * kOne + (b - a) * fx;
  const int bottom = c * kOne + (d - c) * fx;
  return static_cast<std::uint8_t>((top * kOne + (bottom - top) * fy + (1 << (2 * kBits - 1))) >>
                                   (2 * kBits));
}

template <bool Nearest>
std::uint8_t sample(const Plane& s, int step, int channel, SourcePosition p) {
  if constexpr (Nearest) {
    return s.data[nearest_offset(p, s, step) + channel];
  } else {
    const Taps t = bilinear_taps(p, s, step);
    return lerp(s.data + t.offset + channel, s.stride, step, t.fx, t.fy);
  }
}

// The YUYV chroma plane: sample m of a row holds U at byte 4m+1 and V at 4m+3, co-sited
// with luma pixel 2m, so a luma position x is chroma position x/2 (clamped: the last
// luma column lies half a chroma sample past the last chroma sample).
Plane yuyv_chroma(const Plane& yuyv) { return {yuyv.data, yuyv.stride, yuyv.width / 2, yuyv.height}; }

SourcePosition clamp_to(const Plane& s, std::int32_t x, std::int32_t y) {
  return {std::clamp(x, 0, (s.width - 1) * kOne), std::clamp(y, 0, (s.height - 1) * kOne)};
}

// OpenCV's BT.601 limited-range YUV -> RGB in 20-bit fixed point (modules/imgproc,
// color_yuv: ITUR_BT_601_*), so that the fused path matches cv::COLOR_YUV2BGR_YUYV.
constexpr int kShift = 20;
constexpr int kCY = 1220542, kCUB = 2116026, kCUG = -409993, kCVG = -852492, kCVR = 1673527;

std::uint8_t saturate(int v) { return static_cast<std::uint8_t>(std::clamp(v, 0, 255)); }

void yuv_to_bgr(int y, int u, int v, std::uint8_t* bgr) {
  const int luma = std::max(0, y - 16) * kCY;
  const int round = 1 << (kShift - 1);
  u -= 128;
  v -= 128;
  bgr[0] = saturate((luma + round + kCUB * u) >> kShift);
  bgr[1] = saturate((luma + round + kCVG * v + kCUG * u) >> kShift);
  bgr[2] = saturate((luma + round + kCVR * v) >> kShift);
}

}  // namespace

template <int Channels, int Step, bool Nearest>
void remap_row_packed(const Plane& src, const RowArgs& row) {
  std::uint8_t* out = row.dst;
  for (int i = 0; i < row.count; ++i, out += Channels) {
    const SourcePosition p = row.positions[i];
    if (!inside(p, src)) {
      for (int c = 0; c < Channels; ++c) out[c] = row.fill;
      continue;
    }
    if constexpr (Nearest) {
      const std::uint8_t* s = src.data + nearest_offset(p, src, Step);
      for (int c = 0; c < Channels; ++c) out[c] = s[c];
    } else {
      const Taps t = bilinear_taps(p, src, Step);
      for (int c = 0; c < Channels; ++c)
        out[c] = lerp(src.data + t.offset + c, src.stride, Step, t.fx, t.fy);
    }
  }
}

template <bool Nearest>
void remap_row_yuyv(const Plane& src, const RowArgs& row) {
  const Plane chroma = yuyv_chroma(src);
  std::uint8_t* out = row.dst;
  for (int i = 0; i < row.count; i += 2, out += 4) {
    const SourcePosition even = row.positions[i], odd = row.positions[i + 1];
    out[0] = inside(even, src) ? sample<Nearest>(src, 2, 0, even) : row.fill;
    out[2] = inside(odd, src) ? sample<Nearest>(src, 2, 0, odd) : row.fill;
    // The pair's chroma is sited at its even pixel; fall back to the odd one at the edge
    // of the valid region.
    const SourcePosition* siting = inside(even, src) ? &even : inside(odd, src) ? &odd : nullptr;
    if (siting == nullptr) {
      out[1] = out[3] = kNeutralChroma;
      continue;
    }
    const SourcePosition c = clamp_to(chroma, siting->x >> 1, siting->y);
    out[1] = sample<Nearest>(chroma, 4, 1, c);
    out[3] = sample<Nearest>(chroma, 4, 3, c);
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
    const SourcePosition c = clamp_to(chroma, p.x >> 1, p.y);
    yuv_to_bgr(sample<Nearest>(src, 2, 0, p), sample<Nearest>(chroma, 4, 1, c),
               sample<Nearest>(chroma, 4, 3, c), out);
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
    const std::int32_t x = (a.x + b.x) >> 1, y = (a.y + b.y) >> 1;
    const SourcePosition c = clamp_to(uv, x >> 1, (y - kHalf) >> 1);
    out[0] = sample<Nearest>(uv, 2, 0, c);
    out[1] = sample<Nearest>(uv, 2, 1, c);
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

}  // namespace divcam::remap::detail
