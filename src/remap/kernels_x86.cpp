// x86-64 bilinear kernels for CPUs with SSE4.1, chosen at run time (the release build
// targets the x86-64 baseline, SSE2, and has no -march=native).
//
// Why they are fast: the division model maps an output row to a smooth arc through the
// source, so eight neighbouring output pixels read taps from a small window, usually
// of one or two source rows. Instead of gathering 32 bytes one by one (what cv::remap and
// the portable kernels do), a block loads 16- or 32-byte windows of the rows it touches
// and picks the tap pairs with one byte shuffle (pshufb) per row. Blocks whose taps do
// not fit a window (strong curvature, invalid pixels, the last row or column) go to the
// portable kernel, so the result is bit-identical to it everywhere.
#include "kernels.hpp"

#if defined(__x86_64__)

#include <immintrin.h>

#define DIVCAM_SSE41 __attribute__((target("sse4.1")))

namespace divcam::remap::detail {
namespace {

static_assert(UndistortMap::kFractionBits == 8, "the weights below are 8-bit fractions");

// Eight output pixels whose taps lie in the window at (xmin, ymin): D = x0 - xmin in
// [0, 14] and DY = y0 - ymin in {0, 1}; weights as (1 - f, f) 16-bit pairs.
struct Block {
  int xmin;
  int ymin;
  bool two_rows;   // some DY == 1: three source rows are read
  __m128i dy_one;  // 0xFFFF in the 16-bit lanes whose DY == 1
  __m128i d;       // 16-bit lanes
  __m128i wx[2];   // pixels 0-3, 4-7
  __m128i wy[2];
};

// Decodes eight positions; false when they do not fit a window: some D > max_d, some DY
// > 1, or the window or the row below leaves the plane (`x_limit`: the largest xmin).
// Unsigned minima make every invalid position (far outside the source, see
// UndistortMap) fail the same checks, so no separate validity test is needed.
DIVCAM_SSE41 [[gnu::always_inline]] inline bool decode(const SourcePosition* p, int max_d, int x_limit,
                                                        int y_limit, Block& b) {
  const auto* q = reinterpret_cast<const __m128i*>(p);
  const __m128i q0 = _mm_loadu_si128(q), q1 = _mm_loadu_si128(q + 1), q2 = _mm_loadu_si128(q + 2),
                q3 = _mm_loadu_si128(q + 3);
  constexpr int bits = UndistortMap::kFractionBits;
  // (x, y) interleaved as 16-bit lanes, then x in the low half and y in the high half.
  const __m128i split = _mm_setr_epi8(0, 1, 4, 5, 8, 9, 12, 13, 2, 3, 6, 7, 10, 11, 14, 15);
  const __m128i whole0 = _mm_shuffle_epi8(_mm_packs_epi32(_mm_srai_epi32(q0, bits), _mm_srai_epi32(q1, bits)), split);
  const __m128i whole1 = _mm_shuffle_epi8(_mm_packs_epi32(_mm_srai_epi32(q2, bits), _mm_srai_epi32(q3, bits)), split);
  const __m128i x0 = _mm_unpacklo_epi64(whole0, whole1), y0 = _mm_unpackhi_epi64(whole0, whole1);
  b.xmin = _mm_cvtsi128_si32(_mm_minpos_epu16(x0)) & 0xFFFF;
  b.ymin = _mm_cvtsi128_si32(_mm_minpos_epu16(y0)) & 0xFFFF;
  b.d = _mm_sub_epi16(x0, _mm_set1_epi16(static_cast<short>(b.xmin)));
  const __m128i dy = _mm_sub_epi16(y0, _mm_set1_epi16(static_cast<short>(b.ymin)));
  const __m128i excess = _mm_or_si128(_mm_subs_epu16(b.d, _mm_set1_epi16(static_cast<short>(max_d))),
                                      _mm_subs_epu16(dy, _mm_set1_epi16(1)));
  b.two_rows = !_mm_testz_si128(dy, dy);
  if (!_mm_testz_si128(excess, excess) || b.xmin > x_limit || b.ymin + b.two_rows > y_limit) return false;
  b.dy_one = _mm_cmpeq_epi16(dy, _mm_set1_epi16(1));

  const __m128i mask = _mm_set1_epi32((1 << bits) - 1);
  const __m128i frac0 = _mm_packs_epi32(_mm_and_si128(q0, mask), _mm_and_si128(q1, mask));  // fx fy of 0-3
  const __m128i frac1 = _mm_packs_epi32(_mm_and_si128(q2, mask), _mm_and_si128(q3, mask));
  // (1 - f, f) = (1, 0) + (-f, f) in units of 2^-bits.
  const __m128i dup_x = _mm_setr_epi8(0, 1, 0, 1, 4, 5, 4, 5, 8, 9, 8, 9, 12, 13, 12, 13);
  const __m128i dup_y = _mm_setr_epi8(2, 3, 2, 3, 6, 7, 6, 7, 10, 11, 10, 11, 14, 15, 14, 15);
  const __m128i sign = _mm_setr_epi16(-1, 1, -1, 1, -1, 1, -1, 1);
  const __m128i one = _mm_setr_epi16(1 << bits, 0, 1 << bits, 0, 1 << bits, 0, 1 << bits, 0);
  const __m128i* frac[2] = {&frac0, &frac1};
  for (int k = 0; k < 2; ++k) {
    b.wx[k] = _mm_add_epi16(one, _mm_sign_epi16(_mm_shuffle_epi8(*frac[k], dup_x), sign));
    b.wy[k] = _mm_add_epi16(one, _mm_sign_epi16(_mm_shuffle_epi8(*frac[k], dup_y), sign));
  }
  return true;
}

// The tap pairs (left, right) of the eight pixels in one source row, as bytes l0 r0 l1 r1
// ..: Step 1 (GREY) shuffles one 16-byte window; Step 2 (the Y of YUYV, every other
// byte) two, with the indices >= 16 taken from the second (an index with bit 7 set
// yields 0 in pshufb).
template <int Step>
struct PairShuffle {
  __m128i first;
  __m128i second;

  DIVCAM_SSE41 [[gnu::always_inline]] explicit PairShuffle(__m128i d) {
    // 16-bit lanes (Step d, Step d + Step): low byte the left tap, high byte the right.
    const __m128i left = Step == 1 ? d : _mm_slli_epi16(d, 1);
    const __m128i index = _mm_add_epi16(_mm_or_si128(left, _mm_slli_epi16(left, 8)), _mm_set1_epi16(Step << 8));
    first = Step == 1 ? index : _mm_adds_epu8(index, _mm_set1_epi8(0x70));
    second = _mm_sub_epi8(index, _mm_set1_epi8(16));
  }

  DIVCAM_SSE41 [[gnu::always_inline]] __m128i pairs(const std::uint8_t* window) const {
    const __m128i a = _mm_shuffle_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(window)), first);
    if constexpr (Step == 1) return a;
    const __m128i b = _mm_shuffle_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(window + 16)), second);
    return _mm_or_si128(a, b);
  }
};

// a (1 - fx) + b fx per row, halved to 15 bits, then the rows with fy, rounded to 8 bits:
// the arithmetic (and rounding) of the portable lerp().
DIVCAM_SSE41 [[gnu::always_inline]] inline __m128i interpolate(__m128i top, __m128i bottom, const Block& b) {
  constexpr int bits = UndistortMap::kFractionBits;
  const __m128i zero = _mm_setzero_si128(), halve = _mm_set1_epi32(1), round = _mm_set1_epi32(1 << (2 * bits - 2));
  __m128i value[2];
  for (int k = 0; k < 2; ++k) {
    const __m128i t = k == 0 ? _mm_unpacklo_epi8(top, zero) : _mm_unpackhi_epi8(top, zero);
    const __m128i u = k == 0 ? _mm_unpacklo_epi8(bottom, zero) : _mm_unpackhi_epi8(bottom, zero);
    const __m128i rt = _mm_srli_epi32(_mm_add_epi32(_mm_madd_epi16(t, b.wx[k]), halve), 1);
    const __m128i ru = _mm_srli_epi32(_mm_add_epi32(_mm_madd_epi16(u, b.wx[k]), halve), 1);
    const __m128i rows = _mm_or_si128(rt, _mm_slli_epi32(ru, 16));
    value[k] = _mm_srli_epi32(_mm_add_epi32(_mm_madd_epi16(rows, b.wy[k]), round), 2 * bits - 1);
  }
  const __m128i words = _mm_packs_epi32(value[0], value[1]);
  return _mm_packus_epi16(words, words);
}

template <int Step>
DIVCAM_SSE41 void remap_row_single_sse41(const Plane& src, const RowArgs& row) {
  // A window spans 16 source pixels (16 bytes of GREY, 32 of YUYV); the rows below it
  // must exist too.
  const int x_limit = src.width - 16, y_limit = src.height - 2;
  int i = 0;
  for (; i + 8 <= row.count; i += 8) {
    Block b;
    if (!decode(row.positions + i, 14, x_limit, y_limit, b)) {
      remap_row_packed<1, Step, false>(src, {row.positions + i, 8, row.dst + i, row.fill, row.prefetch});
      continue;
    }
    const PairShuffle<Step> shuffle(b.d);
    const std::uint8_t* r0 = src.data + static_cast<std::size_t>(b.ymin) * src.stride + static_cast<std::size_t>(b.xmin) * Step;
    prefetch(r0, row.prefetch);
    const __m128i p0 = shuffle.pairs(r0), p1 = shuffle.pairs(r0 + src.stride);
    __m128i top = p0, bottom = p1;
    if (b.two_rows) {
      const __m128i p2 = shuffle.pairs(r0 + 2 * src.stride);
      top = _mm_blendv_epi8(p0, p1, b.dy_one);
      bottom = _mm_blendv_epi8(p1, p2, b.dy_one);
    }
    _mm_storel_epi64(reinterpret_cast<__m128i*>(row.dst + i), interpolate(top, bottom, b));
  }
  if (i < row.count) remap_row_packed<1, Step, false>(src, {row.positions + i, row.count - i, row.dst + i, row.fill, row.prefetch});
}

bool cpu_has_sse41() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("sse4.1");
}

}  // namespace

RowKernel accelerated_bilinear(image::PixelFormat source, image::PixelFormat output) {
  static const bool sse41 = cpu_has_sse41();
  if (!sse41) return nullptr;
  using image::PixelFormat;
  if (source == PixelFormat::GREY && output == PixelFormat::GREY) return remap_row_single_sse41<1>;
  if (source == PixelFormat::YUYV && output == PixelFormat::GREY) return remap_row_single_sse41<2>;
  return nullptr;
}

}  // namespace divcam::remap::detail

#else

namespace divcam::remap::detail {
RowKernel accelerated_bilinear(image::PixelFormat, image::PixelFormat) { return nullptr; }
}  // namespace divcam::remap::detail

#endif
