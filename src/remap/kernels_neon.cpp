// aarch64 bilinear kernels with NEON (Advanced SIMD, part of every aarch64 CPU: no run-time
// check). The blocks are those of the x86 kernels (kernels_x86.cpp says why they are fast;
// kernels_blocks.inc holds them): per block of eight output pixels, a window of source
// bytes per source row and a table lookup (tbl: vqtbl1q_u8 for 16-byte windows, vqtbl2q_u8
// for 32-byte ones) that picks the taps, with the rounding of the portable kernels, so that
// the output is bit-identical to them. A NEON register is one 128-bit lane: one block per
// vector (kLanes = 1). Here the operations of kernels_blocks.inc are defined in NEON with
// the meaning of the x86 instructions they are named after.
#include "kernels.hpp"

#if defined(__aarch64__)

#include <arm_neon.h>

#include <algorithm>
#include <cstring>
#include <type_traits>

namespace divcam::remap::detail {
namespace {
namespace neon {

using V = uint8x16_t;
constexpr int kLanes = 1;

#define DIVCAM_OP [[gnu::always_inline, maybe_unused]] inline

// The lanes of V as other element types, and back.
DIVCAM_OP int16x8_t s16(V a) { return vreinterpretq_s16_u8(a); }
DIVCAM_OP uint16x8_t u16(V a) { return vreinterpretq_u16_u8(a); }
DIVCAM_OP int32x4_t s32(V a) { return vreinterpretq_s32_u8(a); }
DIVCAM_OP uint32x4_t u32(V a) { return vreinterpretq_u32_u8(a); }
DIVCAM_OP uint64x2_t u64(V a) { return vreinterpretq_u64_u8(a); }
DIVCAM_OP V v8(int8x16_t a) { return vreinterpretq_u8_s8(a); }
DIVCAM_OP V v8(int16x8_t a) { return vreinterpretq_u8_s16(a); }
DIVCAM_OP V v8(uint16x8_t a) { return vreinterpretq_u8_u16(a); }
DIVCAM_OP V v8(int32x4_t a) { return vreinterpretq_u8_s32(a); }
DIVCAM_OP V v8(uint32x4_t a) { return vreinterpretq_u8_u32(a); }
DIVCAM_OP V v8(uint64x2_t a) { return vreinterpretq_u8_u64(a); }

// One 128-bit lane from its values or from memory; with one lane per vector, the lane is
// the vector.
template <class... Bytes>
DIVCAM_OP V lane_bytes(Bytes... b) {
  return v8(int8x16_t{static_cast<std::int8_t>(b)...});
}
template <class... Words>
DIVCAM_OP V lane_words(Words... w) {
  return v8(int16x8_t{static_cast<std::int16_t>(w)...});
}
DIVCAM_OP V lane_ints(int a, int b, int c, int d) { return v8(int32x4_t{a, b, c, d}); }
DIVCAM_OP V lane_load(const std::int8_t* p) { return v8(vld1q_s8(p)); }
DIVCAM_OP V broadcast128(V v) { return v; }

DIVCAM_OP V set8(char v) { return vdupq_n_u8(static_cast<std::uint8_t>(v)); }
DIVCAM_OP V set16(short v) { return v8(vdupq_n_s16(v)); }
DIVCAM_OP V set32(int v) { return v8(vdupq_n_s32(v)); }
DIVCAM_OP V and_(V a, V b) { return vandq_u8(a, b); }
DIVCAM_OP V or_(V a, V b) { return vorrq_u8(a, b); }
DIVCAM_OP V xor_(V a, V b) { return veorq_u8(a, b); }
DIVCAM_OP V add8(V a, V b) { return vaddq_u8(a, b); }
DIVCAM_OP V add16(V a, V b) { return v8(vaddq_u16(u16(a), u16(b))); }
DIVCAM_OP V sub16(V a, V b) { return v8(vsubq_u16(u16(a), u16(b))); }
DIVCAM_OP V add32(V a, V b) { return v8(vaddq_u32(u32(a), u32(b))); }
DIVCAM_OP V sub32(V a, V b) { return v8(vsubq_u32(u32(a), u32(b))); }
DIVCAM_OP V max_u32(V a, V b) { return v8(vmaxq_u32(u32(a), u32(b))); }
DIVCAM_OP V adds_u8(V a, V b) { return vqaddq_u8(a, b); }
DIVCAM_OP V subs_u16(V a, V b) { return v8(vqsubq_u16(u16(a), u16(b))); }
DIVCAM_OP V min_u16(V a, V b) { return v8(vminq_u16(u16(a), u16(b))); }
// pmulhrsw, (a b + 2^14) >> 15: sqrdmulh is the same but for -2^15 * -2^15, which the
// kernels never multiply (their weights are at most 255 * 2^7).
DIVCAM_OP V mulhrs(V a, V b) { return v8(vqrdmulhq_s16(s16(a), s16(b))); }
DIVCAM_OP V mullo16(V a, V b) { return v8(vmulq_u16(u16(a), u16(b))); }
// pavgw: (a + b + 1) >> 1 unsigned, without overflow.
DIVCAM_OP V avg_u16(V a, V b) { return v8(vrhaddq_u16(u16(a), u16(b))); }
// (a + 2^(N-1)) >> N.
template <int N>
DIVCAM_OP V rounding_shr16(V a) {
  return v8(vrshrq_n_u16(u16(a), N));
}
// The high 16 bits of the 32-bit products.
DIVCAM_OP V mulhi16(V a, V b) {
  return v8(vuzp2q_s16(vreinterpretq_s16_s32(vmull_s16(vget_low_s16(s16(a)), vget_low_s16(s16(b)))),
                       vreinterpretq_s16_s32(vmull_high_s16(s16(a), s16(b)))));
}
DIVCAM_OP V mulhi_u16(V a, V b) {
  return v8(vuzp2q_u16(vreinterpretq_u16_u32(vmull_u16(vget_low_u16(u16(a)), vget_low_u16(u16(b)))),
                       vreinterpretq_u16_u32(vmull_high_u16(u16(a), u16(b)))));
}
// pmaddwd: the sums of the products of neighbouring 16-bit lanes, in 32 bits.
DIVCAM_OP V madd(V a, V b) {
  return v8(vpaddq_s32(vmull_s16(vget_low_s16(s16(a)), vget_low_s16(s16(b))), vmull_high_s16(s16(a), s16(b))));
}
// b - a of each 16-bit lane's bytes a (low) and b (high).
DIVCAM_OP V high_minus_low(V a) {
  return v8(vsubq_u16(vshrq_n_u16(u16(a), 8), vandq_u16(u16(a), vdupq_n_u16(0xFF))));
}
DIVCAM_OP V packs32(V a, V b) { return v8(vqmovn_high_s32(vqmovn_s32(s32(a)), s32(b))); }
DIVCAM_OP V packus16(V a, V b) { return vqmovun_high_s16(vqmovun_s16(s16(a)), s16(b)); }
// pshufb for indices below 16 or with bit 7 set (0), the only ones the blocks use.
DIVCAM_OP V shuffle8(V a, V index) { return vqtbl1q_u8(a, index); }
DIVCAM_OP V unpacklo8(V a, V b) { return vzip1q_u8(a, b); }
DIVCAM_OP V unpackhi8(V a, V b) { return vzip2q_u8(a, b); }
DIVCAM_OP V unpacklo16(V a, V b) { return v8(vzip1q_u16(u16(a), u16(b))); }
DIVCAM_OP V unpackhi16(V a, V b) { return v8(vzip2q_u16(u16(a), u16(b))); }
DIVCAM_OP V unpacklo64(V a, V b) { return v8(vzip1q_u64(u64(a), u64(b))); }
DIVCAM_OP V unpackhi64(V a, V b) { return v8(vzip2q_u64(u64(a), u64(b))); }
template <int N>
DIVCAM_OP V shl16(V a) {
  return v8(vshlq_n_u16(u16(a), N));
}
template <int N>
DIVCAM_OP V shr16(V a) {
  return v8(vshrq_n_u16(u16(a), N));
}
template <int N>
DIVCAM_OP V sar32(V a) {
  return v8(vshrq_n_s32(s32(a), N));
}
// The x86 shuffles of 32-bit lanes and of the low or high four 16-bit lanes by an
// immediate (2 bits per lane), and the blends by one (a lane of b where its bit is set).
template <int Imm>
DIVCAM_OP V shuffle32(V a) {
  const uint32x4_t x = u32(a);
  return v8(__builtin_shufflevector(x, x, Imm & 3, (Imm >> 2) & 3, (Imm >> 4) & 3, (Imm >> 6) & 3));
}
template <int Imm>
DIVCAM_OP V shufflelo16(V a) {
  const uint16x8_t x = u16(a);
  return v8(__builtin_shufflevector(x, x, Imm & 3, (Imm >> 2) & 3, (Imm >> 4) & 3, (Imm >> 6) & 3, 4, 5, 6, 7));
}
template <int Imm>
DIVCAM_OP V shufflehi16(V a) {
  const uint16x8_t x = u16(a);
  return v8(__builtin_shufflevector(x, x, 0, 1, 2, 3, 4 + (Imm & 3), 4 + ((Imm >> 2) & 3), 4 + ((Imm >> 4) & 3),
                                    4 + ((Imm >> 6) & 3)));
}
template <int Imm>
DIVCAM_OP V blend16(V a, V b) {
  const uint16x8_t x = u16(a), y = u16(b);
  return v8(__builtin_shufflevector(x, y, Imm & 1 ? 8 : 0, Imm & 2 ? 9 : 1, Imm & 4 ? 10 : 2, Imm & 8 ? 11 : 3,
                                    Imm & 16 ? 12 : 4, Imm & 32 ? 13 : 5, Imm & 64 ? 14 : 6, Imm & 128 ? 15 : 7));
}
DIVCAM_OP V blend32_odd(V a, V b) { return v8(__builtin_shufflevector(u32(a), u32(b), 0, 5, 2, 7)); }
DIVCAM_OP V eq16(V a, V b) { return v8(vceqq_u16(u16(a), u16(b))); }
// b where the 16-bit lanes of `mask` are all ones, a where zero.
DIVCAM_OP V select(V mask, V a, V b) { return vbslq_u8(mask, b, a); }
DIVCAM_OP bool any(V mask) { return vmaxvq_u32(u32(mask)) != 0; }
// Bit 0: every 16-bit lane of the vector is zero.
DIVCAM_OP unsigned zero_lanes(V v) { return vmaxvq_u32(u32(v)) == 0 ? 1u : 0u; }
DIVCAM_OP V lane_mask(unsigned lanes) { return vdupq_n_u8(lanes & 1 ? 0xFF : 0); }
DIVCAM_OP V load_lanes(const std::uint8_t* const* rows, std::size_t offset) { return vld1q_u8(rows[0] + offset); }
DIVCAM_OP void store8(std::uint8_t* p, V v) { vst1q_u8(p, v); }
DIVCAM_OP void store32(std::int32_t* p, V v) { vst1q_s32(p, s32(v)); }
// The block's first 8 bytes / 16 bytes (one lane: its order is the output's).
template <bool>
DIVCAM_OP void store_lane_halves(std::uint8_t* dst, V v) {
  vst1_u8(dst, vget_low_u8(v));
}
template <bool>
DIVCAM_OP void store_lanes(std::uint8_t* dst, V v) {
  vst1q_u8(dst, v);
}

// The 8 stored entries of a step as they lie in memory, 2 per vector.
DIVCAM_OP void load_step(const SourcePosition* p, V (&q)[4]) {
  for (int i = 0; i < 4; ++i) q[i] = vld1q_u8(reinterpret_cast<const std::uint8_t*>(p + 2 * i));
}
// The whole pixels and the fractions of x and y of the 8 entries as 16-bit lanes: each a
// four-table lookup (vqtbl4q_u8) of the 64 bytes. An entry is x then y, each an int32 of 8
// fractional bits: the fraction in its byte 0, the whole pixel in bytes 1-2 (the AVX-512
// split_step() in kernels_x86.cpp tells why that suffices); the fractions are
// zero-extended (index 0xFF yields 0).
struct FieldIndex {
  std::int8_t x[16], y[16], fx[16], fy[16];
};

constexpr FieldIndex field_index() {
  FieldIndex f{};
  for (int entry = 0; entry < 8; ++entry)
    for (int half = 0; half < 2; ++half) {
      const int at = 2 * entry + half;
      f.x[at] = static_cast<std::int8_t>(8 * entry + 1 + half);
      f.y[at] = static_cast<std::int8_t>(8 * entry + 5 + half);
      f.fx[at] = static_cast<std::int8_t>(half ? -1 : 8 * entry);
      f.fy[at] = static_cast<std::int8_t>(half ? -1 : 8 * entry + 4);
    }
  return f;
}

constexpr FieldIndex kFieldIndex = field_index();

DIVCAM_OP void split_step(const V (&q)[4], V& x, V& y, V& fx, V& fy) {
  const uint8x16x4_t table{{q[0], q[1], q[2], q[3]}};
  x = vqtbl4q_u8(table, lane_load(kFieldIndex.x));
  y = vqtbl4q_u8(table, lane_load(kFieldIndex.y));
  fx = vqtbl4q_u8(table, lane_load(kFieldIndex.fx));
  fy = vqtbl4q_u8(table, lane_load(kFieldIndex.fy));
}
// The even output pixels of a step's positions: entries 0, 2 (c0) and 4, 6 (c1), or 1, 3
// and 5, 7 in a reversed row part (its output runs the other way).
template <bool Reversed>
DIVCAM_OP void even_quads(const V (&q)[4], V& c0, V& c1) {
  c0 = Reversed ? unpackhi64(q[0], q[1]) : unpacklo64(q[0], q[1]);
  c1 = Reversed ? unpackhi64(q[2], q[3]) : unpacklo64(q[2], q[3]);
}

// A source row's 32-byte window and the taps picked from it with one two-table lookup
// (vqtbl2q_u8): the pair indices (kernels_blocks.inc) are below 32.
struct Window32 {
  uint8x16x2_t table;
};
DIVCAM_OP Window32 load_window32(const std::uint8_t* const* rows, std::size_t offset) {
  return {{{vld1q_u8(rows[0] + offset), vld1q_u8(rows[0] + offset + 16)}}};
}
struct TapIndex {
  V index;
};
DIVCAM_OP TapIndex tap_index(V index) { return {index}; }
DIVCAM_OP V taps32(const TapIndex& index, const Window32& w) { return vqtbl2q_u8(w.table, index.index); }

#include "kernels_blocks.inc"

#undef DIVCAM_OP

}  // namespace neon
}  // namespace

StoredRowKernel accelerated_bilinear(image::PixelFormat source, image::PixelFormat output, Kernels kernels) {
  if (kernels != Kernels::fastest && kernels != Kernels::neon) return nullptr;
  return neon::kernel_for(source, output);
}

Nv12ChromaKernel accelerated_nv12_chroma(Kernels kernels) {
  if (kernels != Kernels::fastest && kernels != Kernels::neon) return nullptr;
  return neon::remap_nv12_chroma;
}

}  // namespace divcam::remap::detail

#endif
