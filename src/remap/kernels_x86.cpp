// x86-64 bilinear kernels for CPUs with AVX2 or AVX-512 (BW, VBMI), chosen at run time: the
// release build targets the x86-64 baseline (SSE2) and has no -march=native.
//
// Why they are fast: the division model maps an output row to a smooth arc through the
// source, so eight neighbouring output pixels read their taps from a small window,
// usually of one or two source rows. Instead of gathering the taps byte by byte (what
// cv::remap and the portable kernels do), a block loads 16- or 32-byte windows of the
// rows it touches and picks its taps with one byte shuffle (pshufb) per row, or with
// AVX-512 VBMI one two-table byte permute (vpermt2b) per row of 32-byte windows. Each
// 128-bit lane of a register holds one block: two per AVX2 register, four per AVX-512
// one. A block whose taps do not fit a window (strong curvature, invalid pixels, the last
// row or column) goes to the portable kernel: the output is bit-identical to it
// everywhere. The steps of a row are taken in groups (pairs on AVX-512, fours on AVX2),
// all decoded before any is interpolated: a step is a long dependent chain (positions,
// windows, taps), and a group lets the CPU overlap several of them.
//
// The blocks are written once (kernels_blocks.inc) over a small set of vector
// operations, defined here per instruction set (the few that differ in more than their
// prefix in full: loading and splitting a step's positions, 32-byte-window taps); each
// copy is compiled under its own
// `#pragma GCC target`, in its own namespace with internal linkage, so no code for a
// newer CPU leaks into the baseline.
#include "kernels.hpp"

#if defined(__x86_64__)

#include <immintrin.h>

#include <algorithm>
#include <cstring>
#include <type_traits>

// The block code of one instruction set is compiled under that set's target: GCC's
// target pragma, or clang's attribute pragma, for every function defined in between.
#define DIVCAM_PRAGMA(text) _Pragma(#text)
#if defined(__clang__)
#define DIVCAM_TARGET_BEGIN(isa) DIVCAM_PRAGMA(clang attribute push(__attribute__((target(isa))), apply_to = function))
#define DIVCAM_TARGET_END DIVCAM_PRAGMA(clang attribute pop)
#else
#define DIVCAM_TARGET_BEGIN(isa) DIVCAM_PRAGMA(GCC push_options) DIVCAM_PRAGMA(GCC target(isa))
#define DIVCAM_TARGET_END DIVCAM_PRAGMA(GCC pop_options)
#endif

namespace divcam::remap::detail {
namespace {

// The operations whose intrinsics differ between the instruction sets only by their
// prefix (_mm256 or _mm512) and the width of the bitwise ones (si256 or si512). Not every
// kernel uses every one (clang warns about unused ones).
#define DIVCAM_OP [[gnu::always_inline, maybe_unused]] inline
#define DIVCAM_COMMON_OPS(P, SI)                                                          \
  DIVCAM_OP V set8(char v) { return P##_set1_epi8(v); }                                  \
  DIVCAM_OP V set16(short v) { return P##_set1_epi16(v); }                               \
  DIVCAM_OP V set32(int v) { return P##_set1_epi32(v); }                                 \
  DIVCAM_OP V and_(V a, V b) { return P##_and_##SI(a, b); }                              \
  DIVCAM_OP V or_(V a, V b) { return P##_or_##SI(a, b); }                                \
  DIVCAM_OP V xor_(V a, V b) { return P##_xor_##SI(a, b); }                              \
  DIVCAM_OP V add8(V a, V b) { return P##_add_epi8(a, b); }                              \
  DIVCAM_OP V add16(V a, V b) { return P##_add_epi16(a, b); }                            \
  DIVCAM_OP V sub16(V a, V b) { return P##_sub_epi16(a, b); }                            \
  DIVCAM_OP V add32(V a, V b) { return P##_add_epi32(a, b); }                            \
  DIVCAM_OP V sub32(V a, V b) { return P##_sub_epi32(a, b); }                            \
  DIVCAM_OP V max_u32(V a, V b) { return P##_max_epu32(a, b); }                          \
  DIVCAM_OP V adds_u8(V a, V b) { return P##_adds_epu8(a, b); }                          \
  DIVCAM_OP V subs_u16(V a, V b) { return P##_subs_epu16(a, b); }                        \
  DIVCAM_OP V min_u16(V a, V b) { return P##_min_epu16(a, b); }                          \
  DIVCAM_OP V mulhrs(V a, V b) { return P##_mulhrs_epi16(a, b); }                        \
  DIVCAM_OP V mullo16(V a, V b) { return P##_mullo_epi16(a, b); }                        \
  DIVCAM_OP V avg_u16(V a, V b) { return P##_avg_epu16(a, b); }                          \
  /* (a + 2^(N-1)) >> N for a below 2^15: pmulhrsw by 2^(15-N) */                        \
  template <int N>                                                                       \
  DIVCAM_OP V rounding_shr16(V a) { return P##_mulhrs_epi16(a, P##_set1_epi16(1 << (15 - N))); } \
  DIVCAM_OP V mulhi16(V a, V b) { return P##_mulhi_epi16(a, b); }                        \
  DIVCAM_OP V mulhi_u16(V a, V b) { return P##_mulhi_epu16(a, b); }                      \
  DIVCAM_OP V madd(V a, V b) { return P##_madd_epi16(a, b); }                            \
  /* b - a of each 16-bit lane's bytes a (low) and b (high): pmaddubsw with (-1, 1) */   \
  DIVCAM_OP V high_minus_low(V a) { return P##_maddubs_epi16(a, P##_set1_epi16(0x01FF)); } \
  DIVCAM_OP V packs32(V a, V b) { return P##_packs_epi32(a, b); }                        \
  DIVCAM_OP V packus16(V a, V b) { return P##_packus_epi16(a, b); }                      \
  DIVCAM_OP V shuffle8(V a, V index) { return P##_shuffle_epi8(a, index); }              \
  DIVCAM_OP V unpacklo8(V a, V b) { return P##_unpacklo_epi8(a, b); }                    \
  DIVCAM_OP V unpackhi8(V a, V b) { return P##_unpackhi_epi8(a, b); }                    \
  DIVCAM_OP V unpacklo16(V a, V b) { return P##_unpacklo_epi16(a, b); }                  \
  DIVCAM_OP V unpackhi16(V a, V b) { return P##_unpackhi_epi16(a, b); }                  \
  DIVCAM_OP V unpacklo64(V a, V b) { return P##_unpacklo_epi64(a, b); }                  \
  DIVCAM_OP V unpackhi64(V a, V b) { return P##_unpackhi_epi64(a, b); }                  \
  template <int N>                                                                       \
  DIVCAM_OP V shl16(V a) { return P##_slli_epi16(a, N); }                                \
  template <int N>                                                                       \
  DIVCAM_OP V shr16(V a) { return P##_srli_epi16(a, N); }                                \
  template <int N>                                                                       \
  DIVCAM_OP V sar32(V a) { return P##_srai_epi32(a, N); }                                \
  template <int Imm>                                                                     \
  DIVCAM_OP V shufflelo16(V a) { return P##_shufflelo_epi16(a, Imm); }                   \
  template <int Imm>                                                                     \
  DIVCAM_OP V shufflehi16(V a) { return P##_shufflehi_epi16(a, Imm); }

// One 128-bit lane from its 16 bytes, 8 words or 4 ints, or from memory (the constants of
// kernels_blocks.inc, which broadcast128() spreads to every lane).
template <class... Bytes>
[[gnu::always_inline]] inline __m128i lane_bytes(Bytes... b) {
  return _mm_setr_epi8(static_cast<char>(b)...);
}
template <class... Words>
[[gnu::always_inline]] inline __m128i lane_words(Words... w) {
  return _mm_setr_epi16(static_cast<short>(w)...);
}
[[gnu::always_inline]] inline __m128i lane_ints(int a, int b, int c, int d) { return _mm_setr_epi32(a, b, c, d); }
[[gnu::always_inline]] inline __m128i lane_load(const std::int8_t* p) {
  return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
}

DIVCAM_TARGET_BEGIN("avx2")
namespace avx2 {

using V = __m256i;
constexpr int kLanes = 2;

DIVCAM_COMMON_OPS(_mm256, si256)
// As a vector constructor rather than _mm256_broadcastsi128_si256, which GCC 12 leaves
// as a load and a vinserti128 even for constants: the constructor folds into one
// 32-byte constant (or a vbroadcasti128 of memory).
DIVCAM_OP V broadcast128(__m128i v) {
  const auto q = reinterpret_cast<__v2di>(v);
  return reinterpret_cast<__m256i>(__v4di{q[0], q[1], q[0], q[1]});
}
template <int Imm> DIVCAM_OP V shuffle32(V a) { return _mm256_shuffle_epi32(a, Imm); }
// Words of b where bit w of Imm is set (the same pattern in every lane).
template <int Imm> DIVCAM_OP V blend16(V a, V b) { return _mm256_blend_epi16(a, b, Imm); }
DIVCAM_OP V blend32_odd(V a, V b) { return _mm256_blend_epi32(a, b, 0xAA); }
DIVCAM_OP V eq16(V a, V b) { return _mm256_cmpeq_epi16(a, b); }
// pblendvb: the bytes of b where bit 7 of `mask`'s byte is set, of a elsewhere. In inline
// assembly because GCC 12 turns _mm256_blendv_epi8 into a select on mask < 0 and computes
// that with one more instruction (vpcmpgtb) when the mask is not a comparison's.
DIVCAM_OP V blend_by_bit7(V a, V b, V mask) {
  V r;
  __asm__("vpblendvb %3, %2, %1, %0" : "=x"(r) : "x"(a), "x"(b), "x"(mask));
  return r;
}
// b where the 16-bit lanes of `mask` are all ones, a where zero.
DIVCAM_OP V select(V mask, V a, V b) { return blend_by_bit7(a, b, mask); }
DIVCAM_OP bool any(V mask) { return !_mm256_testz_si256(mask, mask); }
// Bit k: every 16-bit lane of 128-bit lane k is zero. From the zero 64-bit halves (bits
// 2k, 2k + 1 of vmovmskpd), looked up: fewer instructions than tests of a byte mask.
constexpr std::uint8_t kZeroLanesOfHalves[16] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 2, 2, 2, 3};
DIVCAM_OP unsigned zero_lanes(V v) {
  const V zero_halves = _mm256_cmpeq_epi64(v, _mm256_setzero_si256());
  return kZeroLanesOfHalves[_mm256_movemask_pd(_mm256_castsi256_pd(zero_halves))];
}
// All ones in the 128-bit lanes whose bit is set.
DIVCAM_OP V lane_mask(unsigned lanes) {
  return _mm256_setr_m128i(_mm_set1_epi32(lanes & 1 ? -1 : 0), _mm_set1_epi32(lanes & 2 ? -1 : 0));
}
// 16 bytes per lane: lane k from p + k lane_bytes, or from rows[k] + offset.
DIVCAM_OP V load_strided(const void* p, std::ptrdiff_t lane_bytes) {
  const auto* b = static_cast<const std::uint8_t*>(p);
  return _mm256_inserti128_si256(_mm256_castsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i*>(b))),
                                 _mm_loadu_si128(reinterpret_cast<const __m128i*>(b + lane_bytes)), 1);
}
DIVCAM_OP V load_lanes(const std::uint8_t* const* rows, std::size_t offset) {
  return _mm256_inserti128_si256(
      _mm256_castsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i*>(rows[0] + offset))),
      _mm_loadu_si128(reinterpret_cast<const __m128i*>(rows[1] + offset)), 1);
}
DIVCAM_OP void store8(std::uint8_t* p, V v) { _mm256_store_si256(reinterpret_cast<V*>(p), v); }
DIVCAM_OP void store32(std::int32_t* p, V v) { _mm256_store_si256(reinterpret_cast<V*>(p), v); }
// The lanes' first 8 bytes / 16 bytes side by side, in lane order or
// (Reversed) the other way round.
template <bool Reversed>
DIVCAM_OP void store_lane_halves(std::uint8_t* dst, V v) {
  _mm_storeu_si128(reinterpret_cast<__m128i*>(dst),
                   _mm256_castsi256_si128(_mm256_permute4x64_epi64(v, Reversed ? 0x02 : 0x08)));
}
template <bool Reversed>
DIVCAM_OP void store_lanes(std::uint8_t* dst, V v) {
  _mm256_storeu_si256(reinterpret_cast<V*>(dst), Reversed ? _mm256_permute2x128_si256(v, v, 0x01) : v);
}

// The stored entries of a step, lane k's block of 8 from p + 8k, in the layout the next
// two take: vector i holds entries 2i and 2i + 1 of every lane's block.
DIVCAM_OP void load_step(const SourcePosition* p, V (&q)[4]) {
  for (int i = 0; i < 4; ++i) q[i] = load_strided(p + 2 * i, 8 * sizeof(SourcePosition));
}
// The whole pixels and the fractions of x and y of a step's positions (load_step()) as
// 16-bit lanes: lane k's entry i in 16-bit lane i. A whole pixel is bits 8-23 of its
// coordinate, as in the AVX-512 split_step() (which says why that suffices). One byte
// shuffle per vector gathers its two entries' fields into the 32-bit lanes x, y, fx, fy
// of every lane, and a 4x4 transpose of 32-bit lanes puts vector i's in lane i of each
// field: 12 shuffles where shifts, masks and saturating packs took 20 instructions.
DIVCAM_OP void split_step(const V (&q)[4], V& x, V& y, V& fx, V& fy) {
  // An entry is x then y, each an int32 of 8 fractional bits (entry a in bytes 0-7, b in
  // 8-15); the fractions are zero-extended to 16 bits (-1 yields 0).
  const V fields = broadcast128(_mm_setr_epi8(1, 2, 9, 10, 5, 6, 13, 14, 0, -1, 8, -1, 4, -1, 12, -1));
  V t[4];
  for (int i = 0; i < 4; ++i) t[i] = shuffle8(q[i], fields);
  const V xy01 = _mm256_unpacklo_epi32(t[0], t[1]), xy23 = _mm256_unpacklo_epi32(t[2], t[3]);
  const V f01 = _mm256_unpackhi_epi32(t[0], t[1]), f23 = _mm256_unpackhi_epi32(t[2], t[3]);
  x = unpacklo64(xy01, xy23);
  y = unpackhi64(xy01, xy23);
  fx = unpacklo64(f01, f23);
  fy = unpackhi64(f01, f23);
}
// The even output pixels of a step's positions: entries 0, 2 (c0) and 4, 6 (c1) of every
// lane's block, or 1, 3 and 5, 7 in a reversed row part (its output runs the other way).
template <bool Reversed>
DIVCAM_OP void even_quads(const V (&q)[4], V& c0, V& c1) {
  c0 = Reversed ? unpackhi64(q[0], q[1]) : unpacklo64(q[0], q[1]);
  c1 = Reversed ? unpackhi64(q[2], q[3]) : unpacklo64(q[2], q[3]);
}

// A source row's 32-byte windows, one per lane, and the taps picked from them: Step 2
// (every other byte: the Y of YUYV, the U and V of its chroma) and BGR24. Here each
// window's two 16-byte halves are shuffled apart and merged.
struct Window32 {
  V low;   // bytes 0-15 of every lane's window
  V high;  // bytes 16-31
};
DIVCAM_OP Window32 load_window32(const std::uint8_t* const* rows, std::size_t offset) {
  return {load_lanes(rows, offset), load_lanes(rows, offset + 16)};
}
// Byte indices into the lanes' windows (pair indices, kernels_blocks.inc, below 32), as
// taps32() takes them: pshufb reads the low 4 bits of an index in both halves, and bit 4
// of each byte, moved to bit 7 (the 16-bit shift moves the low byte's bits into the high
// byte's bits 0-2 only), picks the half for pblendvb.
struct TapIndex {
  V index;
  V high;  // bit 7 of a byte: the tap lies in `high`
};
DIVCAM_OP TapIndex tap_index(V index) { return {index, shl16<3>(index)}; }
// The tap bytes the indices name.
DIVCAM_OP V taps32(const TapIndex& index, const Window32& w) {
  return blend_by_bit7(shuffle8(w.low, index.index), shuffle8(w.high, index.index), index.high);
}
// The windows of YUYV split into their 16 Y bytes per lane (`luma`) and their 16 U, V
// bytes (`chroma`: U0 V0 U1 V1 ...), which YUYV -> BGR24 picks its taps from with one
// pshufb per tap vector instead of the two and the pblendvb of taps32().
DIVCAM_OP void split_yuyv(const Window32& w, V& luma, V& chroma) {
  const V split = broadcast128(_mm_setr_epi8(0, 2, 4, 6, 8, 10, 12, 14, 1, 3, 5, 7, 9, 11, 13, 15));
  const V low = shuffle8(w.low, split), high = shuffle8(w.high, split);
  luma = unpacklo64(low, high);
  chroma = unpackhi64(low, high);
}
#define DIVCAM_SPLIT_YUYV_WINDOWS
#include "kernels_blocks.inc"
#undef DIVCAM_SPLIT_YUYV_WINDOWS

}  // namespace avx2
DIVCAM_TARGET_END

DIVCAM_TARGET_BEGIN("avx2,bmi2,avx512f,avx512bw,avx512vl,avx512dq,avx512vbmi")
// GCC 12's AVX-512 intrinsics pass a deliberately undefined operand
// (_mm512_undefined_epi32), which -Wmaybe-uninitialized reports once they are inlined.
#if !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif
namespace avx512 {

using V = __m512i;
constexpr int kLanes = 4;

DIVCAM_COMMON_OPS(_mm512, si512)
DIVCAM_OP V broadcast128(__m128i v) { return _mm512_broadcast_i32x4(v); }
template <int Imm> DIVCAM_OP V shuffle32(V a) { return _mm512_shuffle_epi32(a, static_cast<_MM_PERM_ENUM>(Imm)); }
template <int Imm> DIVCAM_OP V blend16(V a, V b) {
  constexpr __mmask32 m = static_cast<__mmask32>(Imm) * 0x01010101u;
  return _mm512_mask_blend_epi16(m, a, b);
}
DIVCAM_OP V blend32_odd(V a, V b) { return _mm512_mask_blend_epi32(0xAAAA, a, b); }
DIVCAM_OP V eq16(V a, V b) { return _mm512_movm_epi16(_mm512_cmpeq_epi16_mask(a, b)); }
DIVCAM_OP V select(V mask, V a, V b) { return _mm512_mask_blend_epi16(_mm512_movepi16_mask(mask), a, b); }
DIVCAM_OP bool any(V mask) { return _mm512_test_epi16_mask(mask, mask) != 0; }
DIVCAM_OP unsigned zero_lanes(V v) {
  // Bits 2k and 2k + 1: the 64-bit halves of lane k that are not zero.
  const unsigned nonzero = _mm512_test_epi64_mask(v, v);
  return ~_pext_u32(nonzero | nonzero >> 1, 0x55) & 0xFu;
}
DIVCAM_OP V lane_mask(unsigned lanes) {
  // Two 64-bit elements per 128-bit lane.
  unsigned m = 0;
  for (int k = 0; k < 4; ++k)
    if (lanes & (1u << k)) m |= 3u << (2 * k);
  return _mm512_movm_epi64(static_cast<__mmask8>(m));
}
DIVCAM_OP V load_strided(const void* p, std::ptrdiff_t lane_bytes) {
  const auto* b = static_cast<const std::uint8_t*>(p);
  V v = _mm512_castsi128_si512(_mm_loadu_si128(reinterpret_cast<const __m128i*>(b)));
  v = _mm512_inserti32x4(v, _mm_loadu_si128(reinterpret_cast<const __m128i*>(b + lane_bytes)), 1);
  v = _mm512_inserti32x4(v, _mm_loadu_si128(reinterpret_cast<const __m128i*>(b + 2 * lane_bytes)), 2);
  return _mm512_inserti32x4(v, _mm_loadu_si128(reinterpret_cast<const __m128i*>(b + 3 * lane_bytes)), 3);
}
DIVCAM_OP V load_lanes(const std::uint8_t* const* rows, std::size_t offset) {
  V v = _mm512_castsi128_si512(_mm_loadu_si128(reinterpret_cast<const __m128i*>(rows[0] + offset)));
  v = _mm512_inserti32x4(v, _mm_loadu_si128(reinterpret_cast<const __m128i*>(rows[1] + offset)), 1);
  v = _mm512_inserti32x4(v, _mm_loadu_si128(reinterpret_cast<const __m128i*>(rows[2] + offset)), 2);
  return _mm512_inserti32x4(v, _mm_loadu_si128(reinterpret_cast<const __m128i*>(rows[3] + offset)), 3);
}
DIVCAM_OP void store8(std::uint8_t* p, V v) { _mm512_store_si512(p, v); }
DIVCAM_OP void store32(std::int32_t* p, V v) { _mm512_store_si512(p, v); }
template <bool Reversed>
DIVCAM_OP void store_lane_halves(std::uint8_t* dst, V v) {
  const V order = Reversed ? _mm512_setr_epi64(6, 4, 2, 0, 0, 0, 0, 0) : _mm512_setr_epi64(0, 2, 4, 6, 0, 0, 0, 0);
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst), _mm512_castsi512_si256(_mm512_permutexvar_epi64(order, v)));
}
template <bool Reversed>
DIVCAM_OP void store_lanes(std::uint8_t* dst, V v) {
  _mm512_storeu_si512(dst, Reversed ? _mm512_shuffle_i64x2(v, v, 0x1B) : v);
}

// A step's positions as they lie in memory, block k (8 entries) in vector k: one 64-byte
// load per block instead of a lane-by-lane transpose.
DIVCAM_OP void load_step(const SourcePosition* p, V (&q)[4]) {
  for (int k = 0; k < 4; ++k) q[k] = _mm512_loadu_si512(p + 8 * k);
}

// The byte permutations that pick the 16-bit fields of 8 entries into each lane: lane k's
// bytes from block k, which is table a (blocks 0, 2) or b (1, 3) of vpermt2b.
struct FieldPicks {
  std::int8_t x[64], y[64], fractions[64];
};

constexpr FieldPicks field_picks() {
  FieldPicks picks{};
  for (int lane = 0; lane < 4; ++lane)
    for (int byte = 0; byte < 16; ++byte) {
      const int table = lane % 2 ? 64 : 0, at = 16 * lane + byte, entry = byte / 2, half = byte % 2;
      // An entry is x then y, each an int32 of 8 fractional bits: the fraction in its
      // byte 0, the whole pixel in bytes 1-2 (split_step() tells why that suffices).
      picks.x[at] = static_cast<std::int8_t>(table + 8 * entry + 1 + half);
      picks.y[at] = static_cast<std::int8_t>(table + 8 * entry + 5 + half);
      picks.fractions[at] = static_cast<std::int8_t>(table + (byte < 8 ? 8 * byte : 8 * (byte - 8) + 4));
    }
  return picks;
}

constexpr FieldPicks kFieldPicks = field_picks();

// Lanes 0-1 from blocks 0-1 and lanes 2-3 from blocks 2-3 with one index: the second
// permutation takes its index from the lanes the first left as they were.
DIVCAM_OP V pick_bytes(const V (&q)[4], const std::int8_t* picks) {
  const V index = _mm512_loadu_si512(picks);
  const V low = _mm512_mask2_permutex2var_epi8(q[0], index, 0x00000000FFFFFFFFull, q[1]);
  return _mm512_mask2_permutex2var_epi8(q[2], low, 0xFFFFFFFF00000000ull, q[3]);
}

// As the AVX2 split_step(), but a whole pixel is bits 8-23 of its coordinate. That is
// exact for every valid position, and above every window limit (at least 2^15) for every
// other coordinate in [-2^23, 2^24), which holds every one a map gives: stored ones are
// valid, in [0, 2^22), or UndistortMap's kInvalid, -2^23; a mirror M - q only applies
// where output pixels mirror onto output pixels, that is with the distortion center
// inside an output of at most 16384 px, so M lies in [-2^22, 2^23) and M - q in
// [-2^23, 2^24).
DIVCAM_OP void split_step(const V (&q)[4], V& x, V& y, V& fx, V& fy) {
  x = pick_bytes(q, kFieldPicks.x);
  y = pick_bytes(q, kFieldPicks.y);
  const V fractions = pick_bytes(q, kFieldPicks.fractions), zero = _mm512_setzero_si512();
  fx = unpacklo8(fractions, zero);
  fy = unpackhi8(fractions, zero);
}

// pick_bytes() for whole entries.
DIVCAM_OP V pick_entries(const V (&q)[4], V index) {
  return _mm512_mask2_permutex2var_epi64(q[2], _mm512_mask2_permutex2var_epi64(q[0], index, 0x0F, q[1]), 0xF0, q[3]);
}

template <bool Reversed>
DIVCAM_OP void even_quads(const V (&q)[4], V& c0, V& c1) {
  // Lane k's entries e, e + 2 (c0) and e + 4, e + 6 (c1) of block k, e = 1 reversed.
  constexpr int e = Reversed ? 1 : 0;
  c0 = pick_entries(q, _mm512_setr_epi64(e, e + 2, 8 + e, 10 + e, e, e + 2, 8 + e, 10 + e));
  c1 = pick_entries(q, _mm512_setr_epi64(e + 4, e + 6, 12 + e, 14 + e, e + 4, e + 6, 12 + e, 14 + e));
}

// As the AVX2 ones, but the windows of lanes 0-1 fill one vector and those of lanes 2-3
// another, so that one two-table byte permute (vpermt2b) picks a row's taps: window k
// is bytes 32k .. 32k + 31 of the pair.
struct Window32 {
  V lanes01;
  V lanes23;
};
DIVCAM_OP V load_window_pair(const std::uint8_t* first, const std::uint8_t* second) {
  return _mm512_inserti64x4(_mm512_castsi256_si512(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(first))),
                            _mm256_loadu_si256(reinterpret_cast<const __m256i*>(second)), 1);
}
DIVCAM_OP Window32 load_window32(const std::uint8_t* const* rows, std::size_t offset) {
  return {load_window_pair(rows[0] + offset, rows[1] + offset), load_window_pair(rows[2] + offset, rows[3] + offset)};
}
struct TapIndex {
  V index;  // 32k + the index in lane k
};
DIVCAM_OP TapIndex tap_index(V index) {
  constexpr long long k32 = 0x2020202020202020, k64 = 2 * k32, k96 = 3 * k32;  // 32k in every byte
  return {_mm512_add_epi8(index, _mm512_setr_epi64(0, 0, k32, k32, k64, k64, k96, k96))};
}
DIVCAM_OP V taps32(const TapIndex& index, const Window32& w) {
  return _mm512_permutex2var_epi8(w.lanes01, index.index, w.lanes23);
}
#include "kernels_blocks.inc"

}  // namespace avx512
#if !defined(__clang__)
#pragma GCC diagnostic pop
#endif
DIVCAM_TARGET_END

#undef DIVCAM_COMMON_OPS
#undef DIVCAM_OP
#undef DIVCAM_TARGET_BEGIN
#undef DIVCAM_TARGET_END
#undef DIVCAM_PRAGMA

struct Cpu {
  bool avx2;
  bool avx512;
};

Cpu detect() {
  __builtin_cpu_init();
  return {__builtin_cpu_supports("avx2") != 0,
          __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&
              __builtin_cpu_supports("avx512vbmi") && __builtin_cpu_supports("bmi2") && __builtin_cpu_supports("avx2")};
}

}  // namespace

namespace {

// The instruction set `kernels` allows on this CPU: 512, 256, or 0 for the portable kernels
// (also for Kernels::neon, which names the kernels of another architecture).
int vector_bits(Kernels kernels) {
  static const Cpu cpu = detect();
  if (kernels == Kernels::portable || kernels == Kernels::neon) return 0;
  if (cpu.avx512 && kernels == Kernels::fastest) return 512;
  return cpu.avx2 ? 256 : 0;
}

}  // namespace

StoredRowKernel accelerated_bilinear(image::PixelFormat source, image::PixelFormat output, Kernels kernels) {
  switch (vector_bits(kernels)) {
    case 512: return avx512::kernel_for(source, output);
    case 256: return avx2::kernel_for(source, output);
    default: return nullptr;
  }
}

Nv12ChromaKernel accelerated_nv12_chroma(Kernels kernels) {
  switch (vector_bits(kernels)) {
    case 512: return avx512::remap_nv12_chroma;
    case 256: return avx2::remap_nv12_chroma;
    default: return nullptr;
  }
}

}  // namespace divcam::remap::detail

#endif
