// x86-64 bilinear kernels for CPUs with AVX2, chosen at run time (the release build
// targets the x86-64 baseline, SSE2, and has no -march=native).
//
// Why they are fast: the division model maps an output row to a smooth arc through the
// source, so eight neighbouring output pixels read their taps from a small window,
// usually of one or two source rows. Instead of gathering the taps byte by byte (what
// cv::remap and the portable kernels do), a block loads 16- or 32-byte windows of the
// rows it touches and picks the tap pairs with one byte shuffle (pshufb) per row. Each
// 128-bit lane of an AVX2 register holds one block, so sixteen pixels go per step. A
// block whose taps do not fit a window (strong curvature, invalid pixels, the last row
// or column) goes to the portable kernel: the output is bit-identical to it everywhere.
#include "kernels.hpp"

#if defined(__x86_64__)

#include <immintrin.h>

#include <algorithm>
#include <cstring>

#define DIVCAM_AVX2 __attribute__((target("avx2")))
#define DIVCAM_INLINE_AVX2 __attribute__((target("avx2"), always_inline)) inline

namespace divcam::remap::detail {
namespace {

constexpr int kBits = UndistortMap::kFractionBits;
static_assert(kBits == 8, "the weights below are 8-bit fractions");

// The mirroring of a stored row (StoredRow) as (x, y) -> offset + sign * (x, y) per
// 32-bit lane of interleaved positions.
struct Mirror {
  __m256i offset;
  __m256i sign;
};

DIVCAM_INLINE_AVX2 Mirror mirror_of(const StoredRow& r, bool flip_x) {
  const int ox = flip_x ? r.max_x : 0, oy = r.flip_y ? r.max_y : 0, sx = flip_x ? -1 : 1, sy = r.flip_y ? -1 : 1;
  return {_mm256_setr_epi32(ox, oy, ox, oy, ox, oy, ox, oy), _mm256_setr_epi32(sx, sy, sx, sy, sx, sy, sx, sy)};
}

// Two positions of block 0 (low lane) and the same two of block 1 (high lane).
DIVCAM_INLINE_AVX2 __m256i load_positions(const SourcePosition* block0, const SourcePosition* block1,
                                          const Mirror& m) {
  const __m256i q = _mm256_inserti128_si256(
      _mm256_castsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i*>(block0))),
      _mm_loadu_si128(reinterpret_cast<const __m128i*>(block1)), 1);
  return _mm256_add_epi32(m.offset, _mm256_sign_epi32(q, m.sign));
}

// Where the blocks of the two lanes read: the top-left tap of the window of each, and
// whether the block fits it.
struct Windows {
  std::size_t offset[2];  // of the window's first byte in the plane
  bool ok[2];

  // A failed lane takes the other lane's window, D and DY, so that every read stays
  // inside the plane; its result is not used.
  DIVCAM_INLINE_AVX2 void settle(__m256i& d, __m256i& dy_one) {
    if (ok[0] == ok[1]) return;
    const int good = ok[0] ? 0 : 1;
    d = good == 0 ? _mm256_permute2x128_si256(d, d, 0x00) : _mm256_permute2x128_si256(d, d, 0x11);
    dy_one = good == 0 ? _mm256_permute2x128_si256(dy_one, dy_one, 0x00)
                       : _mm256_permute2x128_si256(dy_one, dy_one, 0x11);
    offset[1 - good] = offset[good];
  }
};

// Two blocks of eight output pixels, one per lane, in 16-bit lanes. Lane k reads the
// window at (xmin[k], ymin[k]): D = x0 - xmin in [0, 14] and DY = y0 - ymin in {0, 1};
// the fractions are scaled by 2^7 for pmulhrsw (f 2^7 * v 2^7 / 2^15 = f v / 2).
struct Blocks {
  Windows w;
  bool two_rows;   // some DY == 1: three source rows are read
  __m256i dy_one;  // 0xFFFF in the 16-bit lanes whose DY == 1
  __m256i d;
  __m256i fx;
  __m256i fy;
  __m256i q[4];  // the mirrored positions: two per lane in each
};

// The same 16 bytes in both 128-bit lanes.
template <class... Bytes>
DIVCAM_INLINE_AVX2 __m256i in_both_lanes(Bytes... bytes) {
  static_assert(sizeof...(bytes) == 16);
  return _mm256_broadcastsi128_si256(_mm_setr_epi8(static_cast<char>(bytes)...));
}

// The unsigned minimum of the eight 16-bit lanes of each 128-bit lane, in all of them.
DIVCAM_INLINE_AVX2 __m256i lane_minimum(__m256i v) {
  v = _mm256_min_epu16(v, _mm256_shuffle_epi32(v, 0x4E));
  v = _mm256_min_epu16(v, _mm256_shuffle_epi32(v, 0xB1));
  return _mm256_min_epu16(v, _mm256_shufflelo_epi16(_mm256_shufflehi_epi16(v, 0xB1), 0xB1));
}

// The byte offsets ymin stride + xmin step of both lanes' windows (strides below 2^15).
DIVCAM_INLINE_AVX2 void window_offsets(__m256i xmin, __m256i ymin, std::size_t stride, int step, Windows& w) {
  const __m256i offset = _mm256_madd_epi16(_mm256_unpacklo_epi16(xmin, ymin),
                                           _mm256_set1_epi32(step | static_cast<int>(stride) << 16));
  w.offset[0] = static_cast<std::uint32_t>(_mm256_cvtsi256_si32(offset));
  w.offset[1] = static_cast<std::uint32_t>(_mm256_extract_epi32(offset, 4));
}

// Bit k set when every 16-bit lane of `excess` in 128-bit lane k is zero.
DIVCAM_INLINE_AVX2 unsigned zero_lanes(__m256i excess) {
  const auto m = static_cast<unsigned>(_mm256_movemask_epi8(_mm256_cmpeq_epi16(excess, _mm256_setzero_si256())));
  return ((m & 0xFFFFu) == 0xFFFFu ? 1u : 0u) | ((m >> 16) == 0xFFFFu ? 2u : 0u);
}

// Decodes the stored positions p0[0..8) (block 0) and p1[0..8) (block 1). A block fails
// when some D > 14, some DY > 1, or its window or the row below leaves the plane
// (`x_limit`: the largest xmin). Unsigned minima make every invalid position (far
// outside the source, see UndistortMap) fail the same checks. A failed lane copies the
// other lane, so that every read stays inside the plane; its result is not used.
DIVCAM_INLINE_AVX2 void decode(const SourcePosition* p0, const SourcePosition* p1, const Mirror& m, const Plane& src,
                               int step, int x_limit, int y_limit, Blocks& b) {
  const __m256i q0 = load_positions(p0, p1, m), q1 = load_positions(p0 + 2, p1 + 2, m),
                q2 = load_positions(p0 + 4, p1 + 4, m), q3 = load_positions(p0 + 6, p1 + 6, m);
  b.q[0] = q0;
  b.q[1] = q1;
  b.q[2] = q2;
  b.q[3] = q3;
  // (x, y) interleaved as 16-bit lanes, then x in the low half of each lane and y in the high.
  const __m256i split = _mm256_setr_epi8(0, 1, 4, 5, 8, 9, 12, 13, 2, 3, 6, 7, 10, 11, 14, 15, 0, 1, 4, 5, 8, 9,
                                         12, 13, 2, 3, 6, 7, 10, 11, 14, 15);
  const __m256i whole0 = _mm256_shuffle_epi8(
      _mm256_packs_epi32(_mm256_srai_epi32(q0, kBits), _mm256_srai_epi32(q1, kBits)), split);
  const __m256i whole1 = _mm256_shuffle_epi8(
      _mm256_packs_epi32(_mm256_srai_epi32(q2, kBits), _mm256_srai_epi32(q3, kBits)), split);
  const __m256i x0 = _mm256_unpacklo_epi64(whole0, whole1), y0 = _mm256_unpackhi_epi64(whole0, whole1);
  Windows& w = b.w;
  const __m256i xmin = lane_minimum(x0), ymin = lane_minimum(y0);
  window_offsets(xmin, ymin, src.stride, step, w);
  b.d = _mm256_sub_epi16(x0, xmin);
  const __m256i dy = _mm256_sub_epi16(y0, ymin);
  // Unsigned saturating excesses over the limits; the rows read end at max y0 + 1.
  const __m256i excess = _mm256_or_si256(
      _mm256_or_si256(_mm256_subs_epu16(b.d, _mm256_set1_epi16(14)), _mm256_subs_epu16(dy, _mm256_set1_epi16(1))),
      _mm256_or_si256(_mm256_subs_epu16(xmin, _mm256_set1_epi16(static_cast<short>(x_limit))),
                      _mm256_subs_epu16(y0, _mm256_set1_epi16(static_cast<short>(y_limit)))));
  const unsigned fits = zero_lanes(excess);
  w.ok[0] = fits & 1;
  w.ok[1] = fits & 2;
  b.dy_one = _mm256_cmpeq_epi16(dy, _mm256_set1_epi16(1));
  w.settle(b.d, b.dy_one);
  b.two_rows = !_mm256_testz_si256(b.dy_one, b.dy_one);

  const __m256i mask = _mm256_set1_epi32((1 << kBits) - 1);
  const __m256i frac0 = _mm256_shuffle_epi8(_mm256_packs_epi32(_mm256_and_si256(q0, mask), _mm256_and_si256(q1, mask)), split);
  const __m256i frac1 = _mm256_shuffle_epi8(_mm256_packs_epi32(_mm256_and_si256(q2, mask), _mm256_and_si256(q3, mask)), split);
  b.fx = _mm256_slli_epi16(_mm256_unpacklo_epi64(frac0, frac1), 7);
  b.fy = _mm256_slli_epi16(_mm256_unpackhi_epi64(frac0, frac1), 7);
}

// The left and the right taps of a block's pixels in one source row, zero-extended to
// 16-bit lanes by the shuffle itself (pshufb yields 0 for an index with bit 7 set):
// Step 1 (GREY) shuffles one 16-byte window per lane; Step 2 (the Y of YUYV, every other
// byte) two, the indices >= 16 taken from the second.
struct TapShuffle {
  __m256i first;
  __m256i second;
};

template <int Step>
DIVCAM_INLINE_AVX2 TapShuffle tap_shuffle(__m256i index) {
  if constexpr (Step == 1) return {index, index};
  return {_mm256_adds_epu8(index, _mm256_set1_epi8(0x70)),
          _mm256_or_si256(_mm256_sub_epi16(index, _mm256_set1_epi16(16)), _mm256_set1_epi16(-0x8000))};
}

DIVCAM_INLINE_AVX2 __m256i load_windows(const std::uint8_t* w0, const std::uint8_t* w1) {
  return _mm256_inserti128_si256(_mm256_castsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i*>(w0))),
                                 _mm_loadu_si128(reinterpret_cast<const __m128i*>(w1)), 1);
}

template <int Step>
DIVCAM_INLINE_AVX2 __m256i taps(const TapShuffle& s, const std::uint8_t* w0, const std::uint8_t* w1) {
  const __m256i a = _mm256_shuffle_epi8(load_windows(w0, w1), s.first);
  if constexpr (Step == 1) return a;
  return _mm256_or_si256(a, _mm256_shuffle_epi8(load_windows(w0 + 16, w1 + 16), s.second));
}

// The portable lerp() in 16-bit lanes: a row is 2^7 a + ((b - a) fx + 1) / 2 (pmulhrsw of
// (b - a) 2^7 and fx 2^7), the rows combine as top + ((bottom - top) fy + 2^7) / 2^8,
// then round to a level; every step is exact in 16 bits.
DIVCAM_INLINE_AVX2 __m256i lerp_row(__m256i left, __m256i right, __m256i fx) {
  return _mm256_add_epi16(_mm256_slli_epi16(left, 7),
                          _mm256_mulhrs_epi16(_mm256_slli_epi16(_mm256_sub_epi16(right, left), 7), fx));
}

DIVCAM_INLINE_AVX2 __m256i lerp_rows(__m256i top, __m256i bottom, __m256i fy) {
  const __m256i sum = _mm256_add_epi16(top, _mm256_mulhrs_epi16(_mm256_sub_epi16(bottom, top), fy));
  return _mm256_srli_epi16(_mm256_add_epi16(sum, _mm256_set1_epi16(1 << 6)), 7);
}

// What the accelerated kernels convert; each has its portable kernel for the pixels
// no block covers.
enum class Kind { grey, yuyv_grey, bgr, yuyv };

template <Kind K>
constexpr int kOutputBytes = K == Kind::bgr ? 3 : K == Kind::yuyv ? 2 : 1;

// Output pixels [u0, u1) (at most 16) through the portable kernel.
template <Kind K>
void portable_span(const Plane& src, const StoredRowArgs& row, int u0, int u1) {
  SourcePosition positions[16];
  for (int u = u0; u < u1; ++u) positions[u - u0] = row.row.at(u);
  const RowArgs args{positions, u1 - u0, row.dst + u0 * kOutputBytes<K>, row.fill, row.prefetch};
  if constexpr (K == Kind::grey) remap_row_packed<1, 1, false>(src, args);
  if constexpr (K == Kind::yuyv_grey) remap_row_packed<1, 2, false>(src, args);
  if constexpr (K == Kind::bgr) remap_row_packed<3, 3, false>(src, args);
  if constexpr (K == Kind::yuyv) remap_row_yuyv<false>(src, args);
}

// The stored entries a few blocks ahead in the direction the row part runs: the frame
// and its output evict them from the cache between the rows that share them.
template <bool Reversed>
inline void prefetch_entries(const SourcePosition* entries) {
  constexpr std::ptrdiff_t ahead = 64 * static_cast<std::ptrdiff_t>(sizeof(SourcePosition));
  prefetch(reinterpret_cast<const std::uint8_t*>(entries), Reversed ? -ahead : ahead);
}

// The source row pointers of the windows of both lanes.
struct WindowRows {
  const std::uint8_t* r0[2];
  std::size_t stride;

  WindowRows(const Plane& src, const Windows& w) : r0{src.data + w.offset[0], src.data + w.offset[1]}, stride(src.stride) {}
};

// Blocks of eight single-channel pixels (GREY, the Y of YUYV): the bytes of each lane's
// pixels in its low 8 bytes, in output order within the lane.
template <int Step, bool Reversed>
DIVCAM_INLINE_AVX2 __m256i interpolate_single(const Plane& src, const StoredRowArgs& row, const Blocks& b) {
  // Byte indices of the taps in 16-bit lanes: Step d | 0x8000 (left), + Step (right).
  const __m256i left_index = _mm256_or_si256(Step == 1 ? b.d : _mm256_slli_epi16(b.d, 1), _mm256_set1_epi16(-0x8000));
  const TapShuffle left = tap_shuffle<Step>(left_index),
                   right = tap_shuffle<Step>(_mm256_add_epi16(left_index, _mm256_set1_epi16(Step)));
  const WindowRows rows(src, b.w);
  prefetch(rows.r0[0], row.prefetch);
  prefetch(rows.r0[1], row.prefetch);
  __m256i value[3];
  for (int r = 0; r < (b.two_rows ? 3 : 2); ++r) {
    const std::uint8_t* w0 = rows.r0[0] + r * rows.stride;
    const std::uint8_t* w1 = rows.r0[1] + r * rows.stride;
    value[r] = lerp_row(taps<Step>(left, w0, w1), taps<Step>(right, w0, w1), b.fx);
  }
  __m256i top = value[0], bottom = value[1];
  if (b.two_rows) {
    top = _mm256_blendv_epi8(value[0], value[1], b.dy_one);
    bottom = _mm256_blendv_epi8(value[1], value[2], b.dy_one);
  }
  const __m256i words = lerp_rows(top, bottom, b.fy);
  const __m256i out = _mm256_packus_epi16(words, words);
  if constexpr (!Reversed) return out;
  return _mm256_shuffle_epi8(out, in_both_lanes(7, 6, 5, 4, 3, 2, 1, 0, 8, 9, 10, 11, 12, 13, 14, 15));
}

// The low 8 bytes of both lanes side by side, in output order.
template <bool Reversed>
DIVCAM_INLINE_AVX2 __m128i in_output_order(__m256i lanes) {
  return _mm256_castsi256_si128(_mm256_permute4x64_epi64(lanes, Reversed ? 0x02 : 0x08));
}

// Output pixels [u, u + 16) of a row part: stored entries [j, j + 16) in order, or
// reversed (the mirrored right half, whose entries run right to left).
template <int Step, bool Reversed>
DIVCAM_AVX2 void remap_blocks_single(const Plane& src, const StoredRowArgs& row, const Mirror& mirror, int u, int j) {
  constexpr Kind kind = Step == 1 ? Kind::grey : Kind::yuyv_grey;
  // A window spans 16 source pixels (16 bytes of GREY, 32 of YUYV); the rows below it
  // must exist too.
  Blocks b;
  const SourcePosition* entries = row.row.entries + j;
  prefetch_entries<Reversed>(entries);
  decode(entries, entries + 8, mirror, src, Step, src.width - 16, src.height - 2, b);
  if (!b.w.ok[0] && !b.w.ok[1]) {
    portable_span<kind>(src, row, u, u + 16);
    return;
  }
  const __m256i out = interpolate_single<Step, Reversed>(src, row, b);
  if (b.w.ok[0] && b.w.ok[1]) {
    _mm_storeu_si128(reinterpret_cast<__m128i*>(row.dst + u), in_output_order<Reversed>(out));
    return;
  }
  // Lane k covers output pixels [first[k], first[k] + 8).
  const int first[2] = {Reversed ? u + 8 : u, Reversed ? u : u + 8};
  for (int k = 0; k < 2; ++k) {
    if (b.w.ok[k])
      _mm_storel_epi64(reinterpret_cast<__m128i*>(row.dst + first[k]),
                       k == 0 ? _mm256_castsi256_si128(out) : _mm256_extracti128_si256(out, 1));
    else
      portable_span<kind>(src, row, first[k], first[k] + 8);
  }
}

// Four positions per lane (two in each of c0 and c1), as the BGR24 and the chroma blocks
// use them: x0 in 16-bit lanes 0-3 and y0 in 4-7 of D / DY == 1 / the fractions (scaled
// by 2^7); a lane fails when some D > max_d, some DY > 1, xmin > x_limit or y0 > y_limit.
struct Quads {
  Windows w;
  bool two_rows;
  __m256i d;       // D in lanes 0-3
  __m256i dy_one;  // DY == 1 in lanes 4-7
  __m256i frac;    // fx in lanes 0-3, fy in 4-7
};

DIVCAM_INLINE_AVX2 void decode_quads(__m256i c0, __m256i c1, const Plane& src, int step, int max_d, int x_limit,
                                     int y_limit, Quads& quads) {
  const __m256i split = in_both_lanes(0, 1, 4, 5, 8, 9, 12, 13, 2, 3, 6, 7, 10, 11, 14, 15);
  const __m256i whole =
      _mm256_shuffle_epi8(_mm256_packs_epi32(_mm256_srai_epi32(c0, kBits), _mm256_srai_epi32(c1, kBits)), split);
  const __m256i mask = _mm256_set1_epi32((1 << kBits) - 1);
  quads.frac = _mm256_slli_epi16(
      _mm256_shuffle_epi8(_mm256_packs_epi32(_mm256_and_si256(c0, mask), _mm256_and_si256(c1, mask)), split), 7);
  const __m256i y_lanes = _mm256_setr_epi16(0, 0, 0, 0, -1, -1, -1, -1, 0, 0, 0, 0, -1, -1, -1, -1);
  const __m256i xs = _mm256_or_si256(whole, y_lanes), ys = _mm256_or_si256(whole, _mm256_xor_si256(y_lanes, _mm256_set1_epi8(-1)));
  const __m256i xmin = lane_minimum(xs), ymin = lane_minimum(ys);
  Windows& w = quads.w;
  window_offsets(xmin, ymin, src.stride, step, w);
  // D (lanes 0-3) and DY (4-7) within their limits; xmin (0-3) and y0 (4-7) too.
  const __m256i dd = _mm256_blend_epi16(_mm256_sub_epi16(xs, xmin), _mm256_sub_epi16(ys, ymin), 0xF0);
  const __m256i ends = _mm256_blend_epi16(xmin, whole, 0xF0);
  const auto md = static_cast<short>(max_d), xl = static_cast<short>(x_limit), yl = static_cast<short>(y_limit);
  const __m256i excess = _mm256_or_si256(
      _mm256_subs_epu16(dd, _mm256_setr_epi16(md, md, md, md, 1, 1, 1, 1, md, md, md, md, 1, 1, 1, 1)),
      _mm256_subs_epu16(ends, _mm256_setr_epi16(xl, xl, xl, xl, yl, yl, yl, yl, xl, xl, xl, xl, yl, yl, yl, yl)));
  const unsigned fits = zero_lanes(excess);
  w.ok[0] = fits & 1;
  w.ok[1] = fits & 2;
  quads.d = dd;
  quads.dy_one = _mm256_cmpeq_epi16(dd, _mm256_setr_epi16(-1, -1, -1, -1, 1, 1, 1, 1, -1, -1, -1, -1, 1, 1, 1, 1));
  w.settle(quads.d, quads.dy_one);
  quads.two_rows = !_mm256_testz_si256(quads.dy_one, quads.dy_one);
}

// BGR24: two blocks of four output pixels, one per lane; a block's taps must lie in a
// 16-byte window (5 pixels: D = x0 - xmin in [0, 3]) of one or two source rows.
template <bool Reversed>
DIVCAM_AVX2 void remap_blocks_bgr(const Plane& src, const StoredRowArgs& row, const Mirror& mirror, int u, int j) {
  const SourcePosition* p = row.row.entries + j;
  prefetch_entries<Reversed>(p);
  Quads quads;
  // A window of 16 bytes from 3 xmin inside the row: xmin <= width - 6.
  decode_quads(load_positions(p, p + 4, mirror), load_positions(p + 2, p + 6, mirror), src, 3, 3, src.width - 6,
               src.height - 2, quads);
  const Windows& w = quads.w;
  if (!w.ok[0] && !w.ok[1]) {
    portable_span<Kind::bgr>(src, row, u, u + 8);
    return;
  }
  // Per lane, the 12 channel values of its 4 pixels go in two vectors of 16-bit lanes:
  // A = B0 G0 R0 B1 G1 R1 B2 G2 and B = R2 B3 G3 R3 (four unused lanes). The shuffles
  // spread each pixel's D and fx (16-bit lane p) and fy and DY (lane 4+p) to its values;
  // -1 picks zero.
  const __m256i x_a = in_both_lanes(0, 1, 0, 1, 0, 1, 2, 3, 2, 3, 2, 3, 4, 5, 4, 5);
  const __m256i x_b = in_both_lanes(4, 5, 6, 7, 6, 7, 6, 7, -1, -1, -1, -1, -1, -1, -1, -1);
  const __m256i y_a = _mm256_add_epi8(x_a, _mm256_set1_epi8(8));
  const __m256i y_b = _mm256_or_si256(_mm256_add_epi8(x_b, _mm256_set1_epi8(8)), _mm256_cmpeq_epi8(x_b, _mm256_set1_epi8(-1)));
  // Byte indices into the window, 3 d + channel (left tap) and + 3 (right tap), with the
  // high byte 0x80 (zero extension); the unused lanes index nothing.
  const __m256i channel_a = in_both_lanes(0, -128, 1, -128, 2, -128, 0, -128, 1, -128, 2, -128, 0, -128, 1, -128);
  const __m256i channel_b = in_both_lanes(2, -128, 0, -128, 1, -128, 2, -128, -128, -128, -128, -128, -128, -128, -128, -128);
  const __m256i d3 = _mm256_add_epi16(quads.d, _mm256_add_epi16(quads.d, quads.d));
  // d3 < 16: its high byte is 0, which the pick of byte 2p+1 adds to the channel's 0x80.
  const __m256i left_a = _mm256_add_epi8(_mm256_shuffle_epi8(d3, x_a), channel_a),
                left_b = _mm256_add_epi8(_mm256_shuffle_epi8(d3, x_b), channel_b);
  const __m256i right_a = _mm256_add_epi16(left_a, _mm256_set1_epi16(3)),
                right_b = _mm256_add_epi16(left_b, _mm256_set1_epi16(3));
  const __m256i wx_a = _mm256_shuffle_epi8(quads.frac, x_a), wx_b = _mm256_shuffle_epi8(quads.frac, x_b),
                wy_a = _mm256_shuffle_epi8(quads.frac, y_a), wy_b = _mm256_shuffle_epi8(quads.frac, y_b);
  const __m256i one_a = _mm256_shuffle_epi8(quads.dy_one, y_a), one_b = _mm256_shuffle_epi8(quads.dy_one, y_b);

  const WindowRows rows(src, w);
  prefetch(rows.r0[0], row.prefetch);
  prefetch(rows.r0[1], row.prefetch);
  __m256i a[3], b[3];
  for (int r = 0; r < (quads.two_rows ? 3 : 2); ++r) {
    const __m256i window = load_windows(rows.r0[0] + r * rows.stride, rows.r0[1] + r * rows.stride);
    a[r] = lerp_row(_mm256_shuffle_epi8(window, left_a), _mm256_shuffle_epi8(window, right_a), wx_a);
    b[r] = lerp_row(_mm256_shuffle_epi8(window, left_b), _mm256_shuffle_epi8(window, right_b), wx_b);
  }
  __m256i top_a = a[0], bottom_a = a[1], top_b = b[0], bottom_b = b[1];
  if (quads.two_rows) {
    top_a = _mm256_blendv_epi8(a[0], a[1], one_a);
    bottom_a = _mm256_blendv_epi8(a[1], a[2], one_a);
    top_b = _mm256_blendv_epi8(b[0], b[1], one_b);
    bottom_b = _mm256_blendv_epi8(b[1], b[2], one_b);
  }
  // B0 G0 R0 B1 G1 R1 B2 G2 R2 B3 G3 R3 (and four unused bytes) per lane.
  __m256i out = _mm256_packus_epi16(lerp_rows(top_a, bottom_a, wy_a), lerp_rows(top_b, bottom_b, wy_b));
  if constexpr (Reversed) out = _mm256_shuffle_epi8(out, in_both_lanes(9, 10, 11, 6, 7, 8, 3, 4, 5, 0, 1, 2, -1, -1, -1, -1));
  std::uint8_t* dst = row.dst + 3 * u;
  if (w.ok[0] && w.ok[1]) {
    // 24 bytes in output order: the lanes' 12 bytes side by side.
    const __m256i packed = _mm256_permutevar8x32_epi32(
        out, Reversed ? _mm256_setr_epi32(4, 5, 6, 0, 1, 2, 3, 7) : _mm256_setr_epi32(0, 1, 2, 4, 5, 6, 3, 7));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(dst), _mm256_castsi256_si128(packed));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(dst + 16), _mm256_extracti128_si256(packed, 1));
    return;
  }
  // Lane k covers output pixels [first[k], first[k] + 4).
  const int first[2] = {Reversed ? u + 4 : u, Reversed ? u : u + 4};
  alignas(32) std::uint8_t lanes[32];
  _mm256_store_si256(reinterpret_cast<__m256i*>(lanes), out);
  for (int k = 0; k < 2; ++k) {
    if (w.ok[k])
      std::memcpy(row.dst + 3 * first[k], lanes + 16 * k, 12);
    else
      portable_span<Kind::bgr>(src, row, first[k], first[k] + 4);
  }
}

// Chroma positions of luma positions: x / 2 rounded half up (kernels.cpp), y as it is.
DIVCAM_INLINE_AVX2 __m256i chroma_of(__m256i luma) {
  return _mm256_blend_epi32(_mm256_srai_epi32(_mm256_add_epi32(luma, _mm256_set1_epi32(1)), 1), luma, 0xAA);
}

// YUYV -> YUYV: the luma of 16 output pixels as a GREY block, and the chroma of their 8
// pairs, sited at the even pixels (kernels.cpp), as two lanes of 4 chroma samples: U at
// byte 4m+1 and V at 4m+3 of chroma sample m, in 32-byte windows (D <= 6). Blocks that
// do not fit whole go to the portable kernel.
template <bool Reversed>
DIVCAM_AVX2 void remap_blocks_yuyv(const Plane& src, const StoredRowArgs& row, const Mirror& mirror, int u, int j) {
  Blocks b;
  const SourcePosition* entries = row.row.entries + j;
  prefetch_entries<Reversed>(entries);
  decode(entries, entries + 8, mirror, src, 2, src.width - 16, src.height - 2, b);
  // The even output pixels are the even entries, or the odd ones of a reversed row part.
  const __m256i e0 = Reversed ? _mm256_unpackhi_epi64(b.q[0], b.q[1]) : _mm256_unpacklo_epi64(b.q[0], b.q[1]);
  const __m256i e1 = Reversed ? _mm256_unpackhi_epi64(b.q[2], b.q[3]) : _mm256_unpacklo_epi64(b.q[2], b.q[3]);
  Quads quads;
  const int chroma_width = src.width / 2;
  decode_quads(chroma_of(e0), chroma_of(e1), src, 4, 6, chroma_width - 8, src.height - 2, quads);
  if (!(b.w.ok[0] && b.w.ok[1] && quads.w.ok[0] && quads.w.ok[1])) {
    portable_span<Kind::yuyv>(src, row, u, u + 16);
    return;
  }
  const __m128i luma = in_output_order<Reversed>(interpolate_single<2, Reversed>(src, row, b));

  // Values U0 V0 U1 V1 U2 V2 U3 V3 per lane: sample p's D, fx (lane p), fy, DY (lane 4+p).
  const __m256i x_pick = in_both_lanes(0, 1, 0, 1, 2, 3, 2, 3, 4, 5, 4, 5, 6, 7, 6, 7);
  const __m256i y_pick = _mm256_add_epi8(x_pick, _mm256_set1_epi8(8));
  // Byte indices 4 d + 1 (U) or + 3 (V), the right tap 4 further, high byte 0x80.
  const __m256i left_index = _mm256_add_epi8(_mm256_shuffle_epi8(_mm256_slli_epi16(quads.d, 2), x_pick),
                                             in_both_lanes(1, -128, 3, -128, 1, -128, 3, -128, 1, -128, 3, -128, 1,
                                                           -128, 3, -128));
  const TapShuffle left = tap_shuffle<2>(left_index),
                   right = tap_shuffle<2>(_mm256_add_epi16(left_index, _mm256_set1_epi16(4)));
  const __m256i wx = _mm256_shuffle_epi8(quads.frac, x_pick), wy = _mm256_shuffle_epi8(quads.frac, y_pick);
  const WindowRows rows(src, quads.w);
  __m256i value[3];
  for (int r = 0; r < (quads.two_rows ? 3 : 2); ++r) {
    const std::uint8_t* w0 = rows.r0[0] + r * rows.stride;
    const std::uint8_t* w1 = rows.r0[1] + r * rows.stride;
    value[r] = lerp_row(taps<2>(left, w0, w1), taps<2>(right, w0, w1), wx);
  }
  __m256i top = value[0], bottom = value[1];
  if (quads.two_rows) {
    const __m256i one = _mm256_shuffle_epi8(quads.dy_one, y_pick);
    top = _mm256_blendv_epi8(value[0], value[1], one);
    bottom = _mm256_blendv_epi8(value[1], value[2], one);
  }
  const __m256i words = lerp_rows(top, bottom, wy);
  __m256i uv = _mm256_packus_epi16(words, words);
  if constexpr (Reversed) uv = _mm256_shuffle_epi8(uv, in_both_lanes(6, 7, 4, 5, 2, 3, 0, 1, 8, 9, 10, 11, 12, 13, 14, 15));
  const __m128i chroma_bytes = in_output_order<Reversed>(uv);
  std::uint8_t* dst = row.dst + 2 * u;
  _mm_storeu_si128(reinterpret_cast<__m128i*>(dst), _mm_unpacklo_epi8(luma, chroma_bytes));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(dst + 16), _mm_unpackhi_epi8(luma, chroma_bytes));
}

// The blocks of one conversion and how many output pixels one step covers.
template <Kind K>
struct Blocked {
  static constexpr int pixels = K == Kind::bgr ? 8 : 16;
  template <bool Reversed>
  DIVCAM_INLINE_AVX2 static void run(const Plane& src, const StoredRowArgs& row, const Mirror& m, int u, int j) {
    if constexpr (K == Kind::grey) remap_blocks_single<1, Reversed>(src, row, m, u, j);
    if constexpr (K == Kind::yuyv_grey) remap_blocks_single<2, Reversed>(src, row, m, u, j);
    if constexpr (K == Kind::bgr) remap_blocks_bgr<Reversed>(src, row, m, u, j);
    if constexpr (K == Kind::yuyv) remap_blocks_yuyv<Reversed>(src, row, m, u, j);
  }
};

// The two parts of a stored row, block by block. YUYV output keeps its pixel pairs
// whole: the mirrored part starts at an even pixel.
template <Kind K>
DIVCAM_AVX2 void remap_row_avx2(const Plane& src, const StoredRowArgs& row) {
  using B = Blocked<K>;
  const StoredRow& r = row.row;
  if (src.stride > 32767) {  // window offsets are 16-bit products
    for (int u = 0; u < r.width; u += 16) portable_span<K>(src, row, u, std::min(u + 16, r.width));
    return;
  }
  const Mirror direct = mirror_of(r, false), mirrored = mirror_of(r, true);
  const int split = K == Kind::yuyv ? (r.split + 1) & ~1 : r.split;
  int u = 0;
  for (; u + B::pixels <= r.split; u += B::pixels) B::template run<false>(src, row, direct, u, u);
  portable_span<K>(src, row, u, split);
  for (u = split; u + B::pixels <= r.width; u += B::pixels)
    B::template run<true>(src, row, mirrored, u, r.width - B::pixels - u);
  portable_span<K>(src, row, u, r.width);
}

bool cpu_has_avx2() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2");
}

}  // namespace

StoredRowKernel accelerated_bilinear(image::PixelFormat source, image::PixelFormat output) {
  static const bool avx2 = cpu_has_avx2();
  if (!avx2) return nullptr;
  using image::PixelFormat;
  if (source == PixelFormat::GREY && output == PixelFormat::GREY) return remap_row_avx2<Kind::grey>;
  if (source == PixelFormat::YUYV && output == PixelFormat::GREY) return remap_row_avx2<Kind::yuyv_grey>;
  if (source == PixelFormat::BGR24 && output == PixelFormat::BGR24) return remap_row_avx2<Kind::bgr>;
  if (source == PixelFormat::YUYV && output == PixelFormat::YUYV) return remap_row_avx2<Kind::yuyv>;
  return nullptr;
}

}  // namespace divcam::remap::detail

#else

namespace divcam::remap::detail {
StoredRowKernel accelerated_bilinear(image::PixelFormat, image::PixelFormat) { return nullptr; }
}  // namespace divcam::remap::detail

#endif
