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
  int xmin[2];
  int ymin[2];
  bool ok[2];

  // A failed lane takes the other lane's window, D and DY, so that every read stays
  // inside the plane; its result is not used.
  DIVCAM_INLINE_AVX2 void settle(__m256i& d, __m256i& dy_one) {
    if (ok[0] == ok[1]) return;
    const int good = ok[0] ? 0 : 1;
    d = good == 0 ? _mm256_permute2x128_si256(d, d, 0x00) : _mm256_permute2x128_si256(d, d, 0x11);
    dy_one = good == 0 ? _mm256_permute2x128_si256(dy_one, dy_one, 0x00)
                       : _mm256_permute2x128_si256(dy_one, dy_one, 0x11);
    xmin[1 - good] = xmin[good];
    ymin[1 - good] = ymin[good];
  }
};

// Two blocks of eight output pixels, one per lane. Lane k reads the window at
// (xmin[k], ymin[k]): D = x0 - xmin in [0, 14] and DY = y0 - ymin in {0, 1}; the weights
// are (1 - f, f) 16-bit pairs.
struct Blocks {
  Windows w;
  bool two_rows;   // some DY == 1: three source rows are read
  __m256i dy_one;  // 0xFFFF in the 16-bit lanes whose DY == 1
  __m256i d;
  __m256i wx[2];  // pixels 0-3 and 4-7 of each block
  __m256i wy[2];
};

DIVCAM_INLINE_AVX2 int lane_minimum(__m128i v) { return _mm_cvtsi128_si32(_mm_minpos_epu16(v)) & 0xFFFF; }

// v[0] in every 16-bit lane of the low 128-bit lane, v[1] in the high.
DIVCAM_INLINE_AVX2 __m256i per_lane(const int* v) {
  return _mm256_setr_m128i(_mm_set1_epi16(static_cast<short>(v[0])), _mm_set1_epi16(static_cast<short>(v[1])));
}

// Decodes the stored positions p0[0..8) (block 0) and p1[0..8) (block 1). A block fails
// when some D > 14, some DY > 1, or its window or the row below leaves the plane
// (`x_limit`: the largest xmin). Unsigned minima make every invalid position (far
// outside the source, see UndistortMap) fail the same checks. A failed lane copies the
// other lane, so that every read stays inside the plane; its result is not used.
DIVCAM_INLINE_AVX2 void decode(const SourcePosition* p0, const SourcePosition* p1, const Mirror& m, int x_limit,
                               int y_limit, Blocks& b) {
  const __m256i q0 = load_positions(p0, p1, m), q1 = load_positions(p0 + 2, p1 + 2, m),
                q2 = load_positions(p0 + 4, p1 + 4, m), q3 = load_positions(p0 + 6, p1 + 6, m);
  // (x, y) interleaved as 16-bit lanes, then x in the low half of each lane and y in the high.
  const __m256i split = _mm256_setr_epi8(0, 1, 4, 5, 8, 9, 12, 13, 2, 3, 6, 7, 10, 11, 14, 15, 0, 1, 4, 5, 8, 9,
                                         12, 13, 2, 3, 6, 7, 10, 11, 14, 15);
  const __m256i whole0 = _mm256_shuffle_epi8(
      _mm256_packs_epi32(_mm256_srai_epi32(q0, kBits), _mm256_srai_epi32(q1, kBits)), split);
  const __m256i whole1 = _mm256_shuffle_epi8(
      _mm256_packs_epi32(_mm256_srai_epi32(q2, kBits), _mm256_srai_epi32(q3, kBits)), split);
  const __m256i x0 = _mm256_unpacklo_epi64(whole0, whole1), y0 = _mm256_unpackhi_epi64(whole0, whole1);
  Windows& w = b.w;
  w.xmin[0] = lane_minimum(_mm256_castsi256_si128(x0));
  w.xmin[1] = lane_minimum(_mm256_extracti128_si256(x0, 1));
  w.ymin[0] = lane_minimum(_mm256_castsi256_si128(y0));
  w.ymin[1] = lane_minimum(_mm256_extracti128_si256(y0, 1));
  b.d = _mm256_sub_epi16(x0, per_lane(w.xmin));
  const __m256i dy = _mm256_sub_epi16(y0, per_lane(w.ymin));
  const __m256i excess = _mm256_or_si256(_mm256_subs_epu16(b.d, _mm256_set1_epi16(14)),
                                         _mm256_subs_epu16(dy, _mm256_set1_epi16(1)));
  const auto fits = static_cast<unsigned>(_mm256_movemask_epi8(_mm256_cmpeq_epi16(excess, _mm256_setzero_si256())));
  const auto flat = static_cast<unsigned>(_mm256_movemask_epi8(_mm256_cmpeq_epi16(dy, _mm256_setzero_si256())));
  for (int k = 0; k < 2; ++k) {
    const unsigned lane = 0xFFFFu << (16 * k);
    const bool two = (flat & lane) != lane;
    w.ok[k] = (fits & lane) == lane && w.xmin[k] <= x_limit && w.ymin[k] + two <= y_limit;
  }
  b.dy_one = _mm256_cmpeq_epi16(dy, _mm256_set1_epi16(1));
  w.settle(b.d, b.dy_one);
  b.two_rows = !_mm256_testz_si256(b.dy_one, b.dy_one);

  const __m256i mask = _mm256_set1_epi32((1 << kBits) - 1);
  const __m256i frac[2] = {_mm256_packs_epi32(_mm256_and_si256(q0, mask), _mm256_and_si256(q1, mask)),
                           _mm256_packs_epi32(_mm256_and_si256(q2, mask), _mm256_and_si256(q3, mask))};
  // (1 - f, f) = (1, 0) + (-f, f) in units of 2^-kBits.
  const __m256i dup_x = _mm256_setr_epi8(0, 1, 0, 1, 4, 5, 4, 5, 8, 9, 8, 9, 12, 13, 12, 13, 0, 1, 0, 1, 4, 5, 4,
                                         5, 8, 9, 8, 9, 12, 13, 12, 13);
  const __m256i dup_y = _mm256_add_epi8(dup_x, _mm256_set1_epi8(2));
  const __m256i sign = _mm256_set1_epi32(0x0001FFFF);  // (-1, 1)
  const __m256i one = _mm256_set1_epi32(1 << kBits);   // (1, 0)
  for (int k = 0; k < 2; ++k) {
    b.wx[k] = _mm256_add_epi16(one, _mm256_sign_epi16(_mm256_shuffle_epi8(frac[k], dup_x), sign));
    b.wy[k] = _mm256_add_epi16(one, _mm256_sign_epi16(_mm256_shuffle_epi8(frac[k], dup_y), sign));
  }
}

// The tap pairs (left, right) of a block's pixels in one source row, as bytes l0 r0 l1
// r1 ..: Step 1 (GREY) shuffles one 16-byte window per lane; Step 2 (the Y of YUYV, every
// other byte) two, the indices >= 16 taken from the second (pshufb yields 0 for an index
// with bit 7 set).
template <int Step>
struct PairShuffle {
  __m256i first;
  __m256i second;
};

template <int Step>
DIVCAM_INLINE_AVX2 PairShuffle<Step> pair_shuffle(__m256i d) {
  // 16-bit lanes (Step d, Step d + Step): the low byte indexes the left tap, the high the right.
  const __m256i left = Step == 1 ? d : _mm256_slli_epi16(d, 1);
  const __m256i index =
      _mm256_add_epi16(_mm256_or_si256(left, _mm256_slli_epi16(left, 8)), _mm256_set1_epi16(Step << 8));
  if constexpr (Step == 1) return {index, index};
  return {_mm256_adds_epu8(index, _mm256_set1_epi8(0x70)), _mm256_sub_epi8(index, _mm256_set1_epi8(16))};
}

DIVCAM_INLINE_AVX2 __m256i load_windows(const std::uint8_t* w0, const std::uint8_t* w1) {
  return _mm256_inserti128_si256(_mm256_castsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i*>(w0))),
                                 _mm_loadu_si128(reinterpret_cast<const __m128i*>(w1)), 1);
}

template <int Step>
DIVCAM_INLINE_AVX2 __m256i pairs(const PairShuffle<Step>& s, const std::uint8_t* w0, const std::uint8_t* w1) {
  const __m256i a = _mm256_shuffle_epi8(load_windows(w0, w1), s.first);
  if constexpr (Step == 1) return a;
  return _mm256_or_si256(a, _mm256_shuffle_epi8(load_windows(w0 + 16, w1 + 16), s.second));
}

// (left, right) 16-bit tap pairs of the top and the bottom row -> a (1 - fx) + b fx per
// row, halved to 15 bits, then the rows with fy, rounded to 8 bits: the arithmetic (and
// rounding) of the portable lerp(). One value per 32-bit lane.
DIVCAM_INLINE_AVX2 __m256i lerp_pairs(__m256i top, __m256i bottom, __m256i wx, __m256i wy) {
  const __m256i halve = _mm256_set1_epi32(1), round = _mm256_set1_epi32(1 << (2 * kBits - 2));
  const __m256i rt = _mm256_srli_epi32(_mm256_add_epi32(_mm256_madd_epi16(top, wx), halve), 1);
  const __m256i rb = _mm256_srli_epi32(_mm256_add_epi32(_mm256_madd_epi16(bottom, wx), halve), 1);
  const __m256i rows = _mm256_or_si256(rt, _mm256_slli_epi32(rb, 16));
  return _mm256_srli_epi32(_mm256_add_epi32(_mm256_madd_epi16(rows, wy), round), 2 * kBits - 1);
}

// The eight pixels of each lane from their tap-pair bytes; the low 8 bytes of each lane
// hold its block's pixels.
DIVCAM_INLINE_AVX2 __m256i interpolate(__m256i top, __m256i bottom, const Blocks& b) {
  const __m256i zero = _mm256_setzero_si256();
  const __m256i words =
      _mm256_packs_epi32(lerp_pairs(_mm256_unpacklo_epi8(top, zero), _mm256_unpacklo_epi8(bottom, zero), b.wx[0], b.wy[0]),
                         lerp_pairs(_mm256_unpackhi_epi8(top, zero), _mm256_unpackhi_epi8(bottom, zero), b.wx[1], b.wy[1]));
  return _mm256_packus_epi16(words, words);
}

// Output pixels [u0, u1) (at most 16) through the portable kernel.
template <int Channels, int Step>
void portable_span(const Plane& src, const StoredRowArgs& row, int u0, int u1) {
  SourcePosition positions[16];
  for (int u = u0; u < u1; ++u) positions[u - u0] = row.row.at(u);
  remap_row_packed<Channels, Step, false>(src, {positions, u1 - u0, row.dst + u0 * Channels, row.fill, row.prefetch});
}

// The source row pointers of the windows of both lanes.
struct WindowRows {
  const std::uint8_t* r0[2];
  std::size_t stride;

  WindowRows(const Plane& src, const Windows& w, int step) : stride(src.stride) {
    for (int k = 0; k < 2; ++k)
      r0[k] = src.data + static_cast<std::size_t>(w.ymin[k]) * stride + static_cast<std::size_t>(w.xmin[k]) * step;
  }
};

// Output pixels [u, u + 16) of a row part: stored entries [j, j + 16) in order, or
// reversed (the mirrored right half, whose entries run right to left).
template <int Step, bool Reversed>
DIVCAM_AVX2 void remap_blocks_single(const Plane& src, const StoredRowArgs& row, const Mirror& mirror, int u, int j) {
  // A window spans 16 source pixels (16 bytes of GREY, 32 of YUYV); the rows below it
  // must exist too.
  Blocks b;
  const SourcePosition* entries = row.row.entries + j;
  decode(entries, entries + 8, mirror, src.width - 16, src.height - 2, b);
  if (!b.w.ok[0] && !b.w.ok[1]) {
    portable_span<1, Step>(src, row, u, u + 16);
    return;
  }
  const PairShuffle<Step> shuffle = pair_shuffle<Step>(b.d);
  const WindowRows rows(src, b.w, Step);
  prefetch(rows.r0[0], row.prefetch);
  const auto at = [&](int r, int k) { return rows.r0[k] + r * rows.stride; };
  const __m256i p0 = pairs(shuffle, at(0, 0), at(0, 1)), p1 = pairs(shuffle, at(1, 0), at(1, 1));
  __m256i top = p0, bottom = p1;
  if (b.two_rows) {
    const __m256i p2 = pairs(shuffle, at(2, 0), at(2, 1));
    top = _mm256_blendv_epi8(p0, p1, b.dy_one);
    bottom = _mm256_blendv_epi8(p1, p2, b.dy_one);
  }
  __m256i out = interpolate(top, bottom, b);
  if constexpr (Reversed)
    out = _mm256_shuffle_epi8(out, _mm256_setr_epi8(7, 6, 5, 4, 3, 2, 1, 0, 8, 9, 10, 11, 12, 13, 14, 15, 7, 6, 5, 4,
                                                    3, 2, 1, 0, 8, 9, 10, 11, 12, 13, 14, 15));
  // Lane k covers output pixels [first[k], first[k] + 8).
  const int first[2] = {Reversed ? u + 8 : u, Reversed ? u : u + 8};
  if (b.w.ok[0] && b.w.ok[1]) {
    // The two blocks' 8 bytes side by side, in output order.
    const __m256i ordered = _mm256_permute4x64_epi64(out, Reversed ? 0x02 : 0x08);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(row.dst + u), _mm256_castsi256_si128(ordered));
    return;
  }
  for (int k = 0; k < 2; ++k) {
    if (b.w.ok[k])
      _mm_storel_epi64(reinterpret_cast<__m128i*>(row.dst + first[k]),
                       k == 0 ? _mm256_castsi256_si128(out) : _mm256_extracti128_si256(out, 1));
    else
      portable_span<1, Step>(src, row, first[k], first[k] + 8);
  }
}

// BGR24: two blocks of four output pixels, one per lane; a block's taps must lie in a
// 16-byte window (5 pixels: D = x0 - xmin in [0, 3]) of one or two source rows.
template <bool Reversed>
DIVCAM_AVX2 void remap_blocks_bgr(const Plane& src, const StoredRowArgs& row, const Mirror& mirror, int u, int j) {
  const SourcePosition* p = row.row.entries + j;
  const __m256i q0 = load_positions(p, p + 4, mirror), q1 = load_positions(p + 2, p + 6, mirror);
  // Per lane: x0 of its four pixels in 16-bit lanes 0-3, y0 in 4-7.
  const __m256i split = _mm256_setr_epi8(0, 1, 4, 5, 8, 9, 12, 13, 2, 3, 6, 7, 10, 11, 14, 15, 0, 1, 4, 5, 8, 9,
                                         12, 13, 2, 3, 6, 7, 10, 11, 14, 15);
  const __m256i whole =
      _mm256_shuffle_epi8(_mm256_packs_epi32(_mm256_srai_epi32(q0, kBits), _mm256_srai_epi32(q1, kBits)), split);
  const __m256i x_only = _mm256_setr_epi16(0, 0, 0, 0, -1, -1, -1, -1, 0, 0, 0, 0, -1, -1, -1, -1);
  const __m256i xs = _mm256_or_si256(whole, x_only), ys = _mm256_or_si256(whole, _mm256_xor_si256(x_only, _mm256_set1_epi8(-1)));
  Windows w;
  w.xmin[0] = lane_minimum(_mm256_castsi256_si128(xs));
  w.xmin[1] = lane_minimum(_mm256_extracti128_si256(xs, 1));
  w.ymin[0] = lane_minimum(_mm256_castsi256_si128(ys));
  w.ymin[1] = lane_minimum(_mm256_extracti128_si256(ys, 1));
  const __m256i d = _mm256_sub_epi16(xs, per_lane(w.xmin)), dy = _mm256_sub_epi16(ys, per_lane(w.ymin));
  // D in lanes 0-3 and DY in lanes 4-7 of each half; the others are 0xFFFF - min, which
  // the limit test below must ignore: compare after masking them to 0.
  const __m256i limit = _mm256_setr_epi16(3, 3, 3, 3, 1, 1, 1, 1, 3, 3, 3, 3, 1, 1, 1, 1);
  const __m256i dd = _mm256_blend_epi16(d, dy, 0xF0);  // D, DY
  const auto fits = static_cast<unsigned>(_mm256_movemask_epi8(
      _mm256_cmpeq_epi16(_mm256_subs_epu16(dd, limit), _mm256_setzero_si256())));
  const auto flat = static_cast<unsigned>(
      _mm256_movemask_epi8(_mm256_cmpeq_epi16(dd, _mm256_setzero_si256())));
  // A window of 16 bytes from 3 xmin stays in the row: xmin <= width - 6.
  for (int k = 0; k < 2; ++k) {
    const unsigned lane = 0xFFFFu << (16 * k), rows = 0xFF00u << (16 * k);
    const bool two = (flat & rows) != rows;
    w.ok[k] = (fits & lane) == lane && w.xmin[k] <= src.width - 6 && w.ymin[k] + two <= src.height - 2;
  }
  if (!w.ok[0] && !w.ok[1]) {
    portable_span<3, 3>(src, row, u, u + 8);
    return;
  }
  // DY == 1 as a mask of the pixel's 4 bytes (B, G pairs) and of its 2 bytes (R pair).
  __m256i dy_one = _mm256_cmpeq_epi16(dd, _mm256_setr_epi16(-1, -1, -1, -1, 1, 1, 1, 1, -1, -1, -1, -1, 1, 1, 1, 1));
  __m256i dx = d;
  w.settle(dx, dy_one);
  const bool two_rows = !_mm256_testz_si256(dy_one, dy_one);
  const __m256i dy_bg = _mm256_shuffle_epi8(dy_one, _mm256_setr_epi8(8, 9, 8, 9, 10, 11, 10, 11, 12, 13, 12, 13, 14,
                                                                     15, 14, 15, 8, 9, 8, 9, 10, 11, 10, 11, 12, 13,
                                                                     12, 13, 14, 15, 14, 15));
  const __m256i dy_r = _mm256_shuffle_epi8(dy_one, _mm256_setr_epi8(8, 9, 10, 11, 12, 13, 14, 15, -1, -1, -1, -1, -1,
                                                                    -1, -1, -1, 8, 9, 10, 11, 12, 13, 14, 15, -1, -1,
                                                                    -1, -1, -1, -1, -1, -1));
  // Byte indices into the window: pixel k's pairs (B, G) = (3d, 3d+3, 3d+1, 3d+4) and
  // R = (3d+2, 3d+5).
  const __m256i d3 = _mm256_add_epi16(dx, _mm256_add_epi16(dx, dx));
  const __m256i bg_index = _mm256_add_epi8(
      _mm256_shuffle_epi8(d3, _mm256_setr_epi8(0, 0, 0, 0, 2, 2, 2, 2, 4, 4, 4, 4, 6, 6, 6, 6, 0, 0, 0, 0, 2, 2, 2,
                                               2, 4, 4, 4, 4, 6, 6, 6, 6)),
      _mm256_setr_epi8(0, 3, 1, 4, 0, 3, 1, 4, 0, 3, 1, 4, 0, 3, 1, 4, 0, 3, 1, 4, 0, 3, 1, 4, 0, 3, 1, 4, 0, 3, 1, 4));
  const __m256i r_index = _mm256_add_epi8(
      _mm256_shuffle_epi8(d3, _mm256_setr_epi8(0, 0, 2, 2, 4, 4, 6, 6, -1, -1, -1, -1, -1, -1, -1, -1, 0, 0, 2, 2,
                                               4, 4, 6, 6, -1, -1, -1, -1, -1, -1, -1, -1)),
      _mm256_setr_epi8(2, 5, 2, 5, 2, 5, 2, 5, 0, 0, 0, 0, 0, 0, 0, 0, 2, 5, 2, 5, 2, 5, 2, 5, 0, 0, 0, 0, 0, 0, 0, 0));

  const WindowRows rows(src, w, 3);
  prefetch(rows.r0[0], row.prefetch);
  __m256i bg[3], r[3];
  const int rows_read = two_rows ? 3 : 2;
  for (int k = 0; k < rows_read; ++k) {
    const __m256i window = load_windows(rows.r0[0] + k * rows.stride, rows.r0[1] + k * rows.stride);
    bg[k] = _mm256_shuffle_epi8(window, bg_index);
    r[k] = _mm256_shuffle_epi8(window, r_index);
  }
  __m256i bg_top = bg[0], bg_bottom = bg[1], r_top = r[0], r_bottom = r[1];
  if (two_rows) {
    bg_top = _mm256_blendv_epi8(bg[0], bg[1], dy_bg);
    bg_bottom = _mm256_blendv_epi8(bg[1], bg[2], dy_bg);
    r_top = _mm256_blendv_epi8(r[0], r[1], dy_r);
    r_bottom = _mm256_blendv_epi8(r[1], r[2], dy_r);
  }

  // Weights (1 - f, f) per pixel, as for the single-channel blocks.
  const __m256i mask = _mm256_set1_epi32((1 << kBits) - 1);
  const __m256i frac = _mm256_packs_epi32(_mm256_and_si256(q0, mask), _mm256_and_si256(q1, mask));
  const __m256i dup_x = _mm256_setr_epi8(0, 1, 0, 1, 4, 5, 4, 5, 8, 9, 8, 9, 12, 13, 12, 13, 0, 1, 0, 1, 4, 5, 4,
                                         5, 8, 9, 8, 9, 12, 13, 12, 13);
  const __m256i sign = _mm256_set1_epi32(0x0001FFFF), one = _mm256_set1_epi32(1 << kBits);
  const __m256i wx = _mm256_add_epi16(one, _mm256_sign_epi16(_mm256_shuffle_epi8(frac, dup_x), sign));
  const __m256i wy = _mm256_add_epi16(
      one, _mm256_sign_epi16(_mm256_shuffle_epi8(frac, _mm256_add_epi8(dup_x, _mm256_set1_epi8(2))), sign));
  const __m256i zero = _mm256_setzero_si256();
  const __m256i wx01 = _mm256_shuffle_epi32(wx, 0x50), wx23 = _mm256_shuffle_epi32(wx, 0xFA);  // (w0 w0 w1 w1), (w2 w2 w3 w3)
  const __m256i wy01 = _mm256_shuffle_epi32(wy, 0x50), wy23 = _mm256_shuffle_epi32(wy, 0xFA);
  const __m256i bg01 = lerp_pairs(_mm256_unpacklo_epi8(bg_top, zero), _mm256_unpacklo_epi8(bg_bottom, zero), wx01, wy01);
  const __m256i bg23 = lerp_pairs(_mm256_unpackhi_epi8(bg_top, zero), _mm256_unpackhi_epi8(bg_bottom, zero), wx23, wy23);
  const __m256i red = lerp_pairs(_mm256_unpacklo_epi8(r_top, zero), _mm256_unpacklo_epi8(r_bottom, zero), wx, wy);
  // B0 G0 B1 G1 B2 G2 B3 G3 R0 R1 R2 R3 .. -> B0 G0 R0 B1 G1 R1 B2 G2 R2 B3 G3 R3 per lane.
  const __m256i bytes = _mm256_packus_epi16(_mm256_packs_epi32(bg01, bg23), _mm256_packs_epi32(red, red));
  const __m256i order = Reversed ? _mm256_setr_epi8(6, 7, 11, 4, 5, 10, 2, 3, 9, 0, 1, 8, -1, -1, -1, -1, 6, 7, 11,
                                                    4, 5, 10, 2, 3, 9, 0, 1, 8, -1, -1, -1, -1)
                                 : _mm256_setr_epi8(0, 1, 8, 2, 3, 9, 4, 5, 10, 6, 7, 11, -1, -1, -1, -1, 0, 1, 8,
                                                    2, 3, 9, 4, 5, 10, 6, 7, 11, -1, -1, -1, -1);
  const __m256i out = _mm256_shuffle_epi8(bytes, order);
  // Lane k covers output pixels [first[k], first[k] + 4).
  const int first[2] = {Reversed ? u + 4 : u, Reversed ? u : u + 4};
  std::uint8_t* dst = row.dst + 3 * u;
  if (w.ok[0] && w.ok[1]) {
    // 24 bytes in output order: the lanes' 12 bytes side by side.
    const __m256i packed = _mm256_permutevar8x32_epi32(
        out, Reversed ? _mm256_setr_epi32(4, 5, 6, 0, 1, 2, 3, 7) : _mm256_setr_epi32(0, 1, 2, 4, 5, 6, 3, 7));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(dst), _mm256_castsi256_si128(packed));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(dst + 16), _mm256_extracti128_si256(packed, 1));
    return;
  }
  alignas(32) std::uint8_t lanes[32];
  _mm256_store_si256(reinterpret_cast<__m256i*>(lanes), out);
  for (int k = 0; k < 2; ++k) {
    if (w.ok[k])
      std::memcpy(row.dst + 3 * first[k], lanes + 16 * k, 12);
    else
      portable_span<3, 3>(src, row, first[k], first[k] + 4);
  }
}

// The blocks of one conversion: Pixels output pixels per step, and the portable
// kernel's format for the pixels no block covers.
template <int Channels, int Step>
struct Blocked {
  static constexpr int pixels = Channels == 1 ? 16 : 8;
  template <bool Reversed>
  DIVCAM_INLINE_AVX2 static void run(const Plane& src, const StoredRowArgs& row, const Mirror& m, int u, int j) {
    if constexpr (Channels == 1)
      remap_blocks_single<Step, Reversed>(src, row, m, u, j);
    else
      remap_blocks_bgr<Reversed>(src, row, m, u, j);
  }
};

// The two parts of a stored row, block by block.
template <int Channels, int Step>
DIVCAM_AVX2 void remap_row_avx2(const Plane& src, const StoredRowArgs& row) {
  using B = Blocked<Channels, Step>;
  const StoredRow& r = row.row;
  const Mirror direct = mirror_of(r, false), mirrored = mirror_of(r, true);
  int u = 0;
  for (; u + B::pixels <= r.split; u += B::pixels) B::template run<false>(src, row, direct, u, u);
  portable_span<Channels, Step>(src, row, u, r.split);
  for (u = r.split; u + B::pixels <= r.width; u += B::pixels)
    B::template run<true>(src, row, mirrored, u, r.width - B::pixels - u);
  portable_span<Channels, Step>(src, row, u, r.width);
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
  if (source == PixelFormat::GREY && output == PixelFormat::GREY) return remap_row_avx2<1, 1>;
  if (source == PixelFormat::YUYV && output == PixelFormat::GREY) return remap_row_avx2<1, 2>;
  if (source == PixelFormat::BGR24 && output == PixelFormat::BGR24) return remap_row_avx2<3, 3>;
  return nullptr;
}

}  // namespace divcam::remap::detail

#else

namespace divcam::remap::detail {
StoredRowKernel accelerated_bilinear(image::PixelFormat, image::PixelFormat) { return nullptr; }
}  // namespace divcam::remap::detail

#endif
