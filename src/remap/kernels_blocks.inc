// The block kernels, written once over the vector operations of one instruction set:
// kernels_x86.cpp includes this file in a namespace per instruction set (AVX2, AVX-512),
// under its `#pragma GCC target`, and kernels_neon.cpp once for NEON, after defining there:
//   V, kLanes        the vector and its number of 128-bit lanes (each holds one block)
//   the operations   add16 .. store_lanes with the x86 meaning of their names (see the
//                    AVX2 ones in kernels_x86.cpp), and lane_bytes, lane_words, lane_ints,
//                    lane_load: one 128-bit lane from its values or from memory
// Everything here works per 128-bit lane, the way the byte shuffle (pshufb, tbl) does; the
// byte indices of shuffle8() are below 16 or have bit 7 set, where pshufb and tbl agree.

constexpr int kBits = UndistortMap::kFractionBits;
static_assert(kBits == 8, "the fractions below are 8-bit");

// The same 16 bytes (8 words) in every 128-bit lane.
template <class... Bytes>
[[gnu::always_inline]] inline V bytes(Bytes... b) {
  static_assert(sizeof...(b) == 16);
  return broadcast128(lane_bytes(b...));
}
template <class... Words>
[[gnu::always_inline]] inline V words(Words... w) {
  static_assert(sizeof...(w) == 8);
  return broadcast128(lane_words(w...));
}

// The mirroring of a stored row (StoredRow) per 32-bit lane of interleaved (x, y):
// (q ^ s) - s + offset with s = -1 negates, s = 0 keeps; `shift` is offset - s.
struct Mirror {
  V sign;
  V shift;

  [[gnu::always_inline]] V operator()(V q) const { return add32(xor_(q, sign), shift); }
};

inline Mirror mirror_of(const StoredRow& r, bool flip_x) {
  const int ox = flip_x ? r.mirror_x : 0, oy = r.flip_y ? r.mirror_y : 0, sx = flip_x ? -1 : 0, sy = r.flip_y ? -1 : 0;
  return {broadcast128(lane_ints(sx, sy, sx, sy)), broadcast128(lane_ints(ox - sx, oy - sy, ox - sx, oy - sy))};
}

// The unsigned minimum of the eight 16-bit lanes of each 128-bit lane, in all of them.
[[gnu::always_inline]] inline V lane_minimum(V v) {
  v = min_u16(v, shuffle32<0x4E>(v));
  v = min_u16(v, shuffle32<0xB1>(v));
  return min_u16(v, shufflelo16<0xB1>(shufflehi16<0xB1>(v)));
}

// Where the lanes' blocks read: the byte offset of each window in the plane, and which
// blocks fit their window (bit k for lane k).
struct Windows {
  std::size_t offset[kLanes];
  unsigned ok;

  bool all() const { return ok == (1u << kLanes) - 1; }
  bool fits(int k) const { return (ok >> k) & 1; }

  // A failed lane reads a good lane's window with D = 0 and DY = 0, so that every read
  // stays inside the plane; its result is not used.
  [[gnu::always_inline]] void settle(V& d, V& dy_one) {
    if (all() || ok == 0) return;
    const V keep = lane_mask(ok);
    d = and_(d, keep);
    dy_one = and_(dy_one, keep);
    const int good = __builtin_ctz(ok);
    for (int k = 0; k < kLanes; ++k)
      if (!fits(k)) offset[k] = offset[good];
  }
};

// ymin stride + xmin step of each lane (strides below 2^15).
[[gnu::always_inline]] inline void window_offsets(V xmin, V ymin, std::size_t stride, int step, Windows& w) {
  alignas(64) std::int32_t lanes[4 * kLanes];
  store32(lanes, madd(unpacklo16(xmin, ymin), set32(step | static_cast<int>(stride) << 16)));
  for (int k = 0; k < kLanes; ++k) w.offset[k] = static_cast<std::uint32_t>(lanes[4 * k]);
}

// Blocks of eight output pixels, one per lane, in 16-bit lanes. Lane k reads its window:
// D = x0 - xmin in [0, 14] and DY = y0 - ymin in {0, 1}; fx as it is (the 16-bit
// product of lerp_row()), fy scaled by 2^7 for pmulhrsw (f 2^7 * v 2^7 / 2^15 = f v / 2).
struct Blocks {
  Windows w;
  bool two_rows;  // some DY == 1: three source rows are read
  V dy_one;       // 0xFFFF in the 16-bit lanes whose DY == 1
  V d;
  V fx;
  V fy;
  V q[4];  // the mirrored positions in the layout of load_step()
  // YUYV -> BGR24 (decode_positions() with_chroma): D and the fraction of every pixel's
  // chroma position in the same window.
  V chroma_d;
  V chroma_fx;
};

// The smaller of the first and the last of the eight 16-bit lanes of each 128-bit lane,
// in all of them.
[[gnu::always_inline]] inline V end_minimum(V v) {
  return min_u16(shuffle8(v, bytes(0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1)),
                 shuffle8(v, bytes(14, 15, 14, 15, 14, 15, 14, 15, 14, 15, 14, 15, 14, 15, 14, 15)));
}

// Decodes the mirrored positions in b.q, 8 per lane. A block fails when some D > max_d,
// some DY > 1, or its window or the row below leaves the plane (`x_limit`: the largest
// xmin). Unsigned minima make every invalid position (far outside the source, see
// UndistortMap) fail the same checks. With `with_chroma` (YUYV -> BGR24) the windows
// start at even pixels, where a YUYV pair starts, so that they also hold the U and V
// samples of their pixels' chroma positions (b.chroma_d, b.chroma_fx), and a block also
// fails when a chroma D exceeds 6.
[[gnu::always_inline]] inline void decode_positions(const Plane& src, int step, int max_d, int x_limit, int y_limit,
                                                    bool with_chroma, Blocks& b) {
  V x0, y0, fx, fy;
  split_step(b.q, x0, y0, fx, fy);
  // A block's window starts at its smallest x and y, which lie at one of its ends: the
  // steps of a row part stay on one side of the distortion center, where the radial map
  // moves x and y monotonically along the row. A block where they do not (a lens folding
  // back near its domain's edge) fails the checks of D and DY below.
  V xmin = end_minimum(x0);
  const V ymin = end_minimum(y0);
  if (with_chroma) xmin = and_(xmin, set16(-2));
  window_offsets(xmin, ymin, src.stride, step, b.w);
  b.d = sub16(x0, xmin);
  const V dy = sub16(y0, ymin);
  // Unsigned saturating excesses over the limits; the rows read end at max y0 + 1.
  V excess = or_(or_(subs_u16(b.d, set16(static_cast<short>(max_d))), subs_u16(dy, set16(1))),
                 or_(subs_u16(xmin, set16(static_cast<short>(x_limit))),
                     subs_u16(y0, set16(static_cast<short>(y_limit)))));
  if (with_chroma) {
    // The chroma position (x + 1) / 2 (rounded down) of x = 2^8 X + F has the whole pixel
    // (X + [F = 255]) / 2, which lies (D + [F = 255]) / 2 chroma samples into the window
    // of even xmin, and the fraction ((X & 1) 2^7 + (F + 1) / 2) mod 2^8.
    const V f1 = add16(fx, set16(1));
    b.chroma_d = shr16<1>(add16(b.d, shr16<8>(f1)));
    b.chroma_fx = and_(add16(shl16<7>(and_(x0, set16(1))), shr16<1>(f1)), set16(0xFF));
    excess = or_(excess, subs_u16(b.chroma_d, set16(6)));
  }
  b.w.ok = zero_lanes(excess);
  b.dy_one = eq16(dy, set16(1));
  b.w.settle(b.d, b.dy_one);
  b.two_rows = any(b.dy_one);

  b.fx = fx;
  b.fy = shl16<7>(fy);
}

// The same from the stored entries of a step (lane k's block from p + 8k).
[[gnu::always_inline]] inline void decode(const SourcePosition* p, const Mirror& m, const Plane& src, int step,
                                          int max_d, int x_limit, int y_limit, bool with_chroma, Blocks& b) {
  load_step(p, b.q);
  for (V& q : b.q) q = m(q);
  decode_positions(src, step, max_d, x_limit, y_limit, with_chroma, b);
}

// The source rows of the lanes' windows.
struct WindowRows {
  const std::uint8_t* r0[kLanes];
  std::size_t stride;

  WindowRows(const Plane& src, const Windows& w) : stride(src.stride) {
    for (int k = 0; k < kLanes; ++k) r0[k] = src.data + w.offset[k];
  }
  [[gnu::always_inline]] V load(int row) const { return load_lanes(r0, row * stride); }
  [[gnu::always_inline]] Window32 load32(int row) const { return load_window32(r0, row * stride); }
};

// Prefetches the windows the next two source rows of this half of the image will need:
// every lane's window, `ahead` (StoredRowArgs::prefetch) and one row further (the
// curved path of a row through the source defeats the hardware prefetcher).
inline void prefetch_windows(const WindowRows& rows, std::ptrdiff_t ahead, int window_bytes) {
  const std::ptrdiff_t further = ahead + (ahead > 0 ? 1 : -1) * static_cast<std::ptrdiff_t>(rows.stride);
  prefetch(rows.r0[0], ahead);
  for (int k = 0; k < kLanes; ++k) {
    prefetch(rows.r0[k] + window_bytes - 1, ahead);
    prefetch(rows.r0[k] + window_bytes - 1, further);
  }
}

// The taps of a block's pixels in one source row. Step 1 (GREY) shuffles one 16-byte
// window per lane, one shuffle for the left taps and one for the right, zero-extended to
// 16-bit lanes (pshufb yields 0 for an index with bit 7 set). Step 2 (every other byte:
// the Y of YUYV, the U and V of its chroma) and BGR24 pick both taps of a pixel from
// 32-byte windows at once (taps32()), the left one in the low byte of its 16-bit lane and
// the right one in the high byte, from a pair index: the left byte index of a 16-bit lane
// (below 2^8) in its low byte, the right one, right_offset bytes further, in its high byte.
[[gnu::always_inline]] inline V pair_index(V left, int right_offset) {
  return add16(or_(left, shl16<8>(left)), set16(static_cast<short>(right_offset << 8)));
}

// The portable lerp() in 16-bit lanes: a row is (2^8 a + (b - a) fx + 1) / 2, whose sum
// lies in [0, 2^16) so that the wrapping 16-bit product and sum are exact and pavgw with
// 0 halves it; the rows combine as top + ((bottom - top) fy + 2^7) / 2^8 (pmulhrsw of
// bottom - top and fy 2^7), then round to a level. From a pair of taps a (low byte) and
// b (high byte), 2^8 a is the pair shifted left and b - a is high_minus_low() (pmaddubsw
// with the weights (-1, 1) on x86).
[[gnu::always_inline]] inline V lerp_row_of(V left_high, V difference, V fx) {
  return avg_u16(add16(left_high, mullo16(difference, fx)), set16(0));
}
[[gnu::always_inline]] inline V lerp_row(V pairs, V fx) { return lerp_row_of(shl16<8>(pairs), high_minus_low(pairs), fx); }
// The same from the taps a and b zero-extended to 16-bit lanes.
[[gnu::always_inline]] inline V lerp_row(V left, V right, V fx) {
  return lerp_row_of(shl16<8>(left), sub16(right, left), fx);
}
[[gnu::always_inline]] inline V lerp_rows(V top, V bottom, V fy) { return add16(top, mulhrs(sub16(bottom, top), fy)); }

// The taps of the two rows a lane interpolates between, picked from those of up to three
// rows (before the interpolation, which then runs on two rows only).
[[gnu::always_inline]] inline void pick_rows(const V* taps, bool three_rows, V dy_one, V& top, V& bottom) {
  top = taps[0];
  bottom = taps[1];
  if (three_rows) {
    top = select(dy_one, taps[0], taps[1]);
    bottom = select(dy_one, taps[1], taps[2]);
  }
}

// 2^-7 levels rounded to levels.
[[gnu::always_inline]] inline V round_fine(V fine) { return rounding_shr16<7>(fine); }

// Interpolated values in 2^-7 levels of N vectors of tap pairs (the left tap in the low
// byte of a 16-bit lane, the right one in the high byte) per source row.
template <bool ThreeRows, int N>
[[gnu::always_inline]] inline void lerp_pairs(const V (&pairs)[N][ThreeRows ? 3 : 2], const V (&fx)[N],
                                              const V (&fy)[N], const V (&dy_one)[N], V (&fine)[N]) {
#pragma GCC unroll 3
  for (int v = 0; v < N; ++v) {
    V top, bottom;
    pick_rows(pairs[v], ThreeRows, dy_one[v], top, bottom);
    fine[v] = lerp_rows(lerp_row(top, fx[v]), lerp_row(bottom, fx[v]), fy[v]);
  }
}

// The same of N vectors of taps in the same 32-byte windows,
// from their tap indices (tap_index() of pair indices) and weights, with every source row
// loaded once for all of them and the row count known, so that everything stays in
// registers.
template <bool ThreeRows, int N>
[[gnu::always_inline]] inline void interpolate_pairs(const WindowRows& rows, const TapIndex (&index)[N],
                                                     const V (&fx)[N], const V (&fy)[N], const V (&dy_one)[N],
                                                     V (&fine)[N]) {
  constexpr int kRows = ThreeRows ? 3 : 2;
  V pairs[N][kRows];
#pragma GCC unroll 3
  for (int r = 0; r < kRows; ++r) {
    const Window32 window = rows.load32(r);
#pragma GCC unroll 3
    for (int v = 0; v < N; ++v) pairs[v][r] = taps32(index[v], window);
  }
  lerp_pairs<ThreeRows>(pairs, fx, fy, dy_one, fine);
}

// Interpolated values of the left tap indices (byte indices in 16-bit lanes) and the right
// ones right_offset bytes further per row of the windows, in 2^-7 levels (the portable
// lerp_fine()) or rounded to levels.
// The row count is a template argument so that the rows' values stay in registers.
template <int Step, bool ThreeRows>
[[gnu::always_inline]] inline V interpolate_rows(const WindowRows& rows, V left_index, int right_offset, V fx, V fy,
                                                 V dy_one) {
  if constexpr (Step == 1) {
    constexpr int kRows = ThreeRows ? 3 : 2;
    // One shuffle per tap: fewer instructions than a shuffle of pairs and their split
    // (at 1080p on AVX2 GREY took 1.59 ms so and 1.66 ms with pairs).
    const V left = or_(left_index, set16(-0x8000)), right = add16(left, set16(static_cast<short>(right_offset)));
    V lefts[kRows], rights[kRows], left_top, left_bottom, right_top, right_bottom;
#pragma GCC unroll 3
    for (int r = 0; r < kRows; ++r) {
      const V window = rows.load(r);
      lefts[r] = shuffle8(window, left);
      rights[r] = shuffle8(window, right);
    }
    pick_rows(lefts, ThreeRows, dy_one, left_top, left_bottom);
    pick_rows(rights, ThreeRows, dy_one, right_top, right_bottom);
    return lerp_rows(lerp_row(left_top, right_top, fx), lerp_row(left_bottom, right_bottom, fx), fy);
  } else {
    const TapIndex index[1] = {tap_index(pair_index(left_index, right_offset))};
    const V fxs[1] = {fx}, fys[1] = {fy}, dy_ones[1] = {dy_one};
    V fine[1];
    interpolate_pairs<ThreeRows>(rows, index, fxs, fys, dy_ones, fine);
    return fine[0];
  }
}

template <int Step>
[[gnu::always_inline]] inline V interpolate(const WindowRows& rows, V left_index, int right_offset, V fx, V fy,
                                            bool two_rows, V dy_one) {
  if (two_rows) return round_fine(interpolate_rows<Step, true>(rows, left_index, right_offset, fx, fy, dy_one));
  return round_fine(interpolate_rows<Step, false>(rows, left_index, right_offset, fx, fy, dy_one));
}

// The largest y0 of a block: a step reads three rows (ymin .. ymin + 2) for all its lanes
// when one of them needs them.
inline int y_limit(const Plane& src) { return src.height - 3; }

// What the kernels convert, how many bytes an output pixel has, how many output pixels a
// lane's block covers, and the portable kernel for what no block covers.
enum class Kind { grey, yuyv_grey, bgr, yuyv, yuyv_bgr };

template <Kind K>
constexpr int kOutputBytes = K == Kind::bgr || K == Kind::yuyv_bgr ? 3 : K == Kind::yuyv ? 2 : 1;
constexpr int kLanePixels = 8;  // output pixels of a lane's block
constexpr int kStepPixels = kLanePixels * kLanes;  // of one step of a row
// Steps decoded together before any is interpolated (see group_entry()). AVX2 steps are
// half as wide, so more of them are needed to keep the CPU busy: at 1080p groups of four
// took GREY from 1.91 to 1.72 ms and BGR24 from 4.2-4.4 to 3.9-4.0 ms; on AVX-512 groups
// of 3 or 4 came within 4% of pairs.
constexpr int kGroup = kLanes == 2 ? 4 : 2;

// Output pixels [u0, u1) (at most one step) through the portable kernel.
template <Kind K>
void portable_span(const Plane& src, const StoredRowArgs& row, int u0, int u1) {
  SourcePosition positions[kStepPixels];
  for (int u = u0; u < u1; ++u) positions[u - u0] = row.row.at(u);
  const RowArgs args{positions, u1 - u0, row.dst + u0 * kOutputBytes<K>, row.fill, row.prefetch};
  if constexpr (K == Kind::grey) remap_row_packed<1, 1, false>(src, args);
  if constexpr (K == Kind::yuyv_grey) remap_row_packed<1, 2, false>(src, args);
  if constexpr (K == Kind::bgr) remap_row_packed<3, 3, false>(src, args);
  if constexpr (K == Kind::yuyv) remap_row_yuyv<false>(src, args);
  if constexpr (K == Kind::yuyv_bgr) remap_row_yuyv_to_bgr<false>(src, args);
}

// The first output pixel of lane k in a step at u: lanes run right to left in a
// reversed (mirrored) row part.
template <bool Reversed>
constexpr int lane_start(int u, int k) {
  return u + kLanePixels * (Reversed ? kLanes - 1 - k : k);
}

// Stores the lanes whose blocks fit (the first bytes of each lane, already in output
// order within the lane) and runs the others through the portable kernel.
template <Kind K, bool Reversed>
[[gnu::always_inline]] inline void store_some(const Plane& src, const StoredRowArgs& row, int u, const Windows& w,
                                              V out) {
  alignas(64) std::uint8_t lanes[16 * kLanes];
  store8(lanes, out);
  for (int k = 0; k < kLanes; ++k) {
    const int first = lane_start<Reversed>(u, k);
    if (w.fits(k))
      std::memcpy(row.dst + first * kOutputBytes<K>, lanes + 16 * k, kLanePixels * kOutputBytes<K>);
    else
      portable_span<K>(src, row, first, first + kLanePixels);
  }
}

// The pixels of one block per lane as bytes in the lane's low 8 bytes, in output order.
template <int Step, bool Reversed>
[[gnu::always_inline]] inline V interpolate_single(const Plane& src, const StoredRowArgs& row, const Blocks& b) {
  // Byte indices of the taps in 16-bit lanes: Step d (left), + Step (right).
  const V left = Step == 1 ? b.d : shl16<1>(b.d);
  const WindowRows rows(src, b.w);
  prefetch_windows(rows, row.prefetch, 16 * Step);
  const V v = interpolate<Step>(rows, left, Step, b.fx, b.fy, b.two_rows, b.dy_one);
  const V out = packus16(v, v);
  if constexpr (!Reversed) return out;
  return shuffle8(out, bytes(7, 6, 5, 4, 3, 2, 1, 0, 8, 9, 10, 11, 12, 13, 14, 15));
}

// The stored entries a few steps ahead in the direction the row part runs: the frame and
// its output evict them from the cache between the rows that share them.
template <bool Reversed>
inline void prefetch_entries(const SourcePosition* entries) {
  constexpr std::ptrdiff_t ahead = 64 * static_cast<std::ptrdiff_t>(sizeof(SourcePosition));
  prefetch(reinterpret_cast<const std::uint8_t*>(entries), Reversed ? -ahead : ahead);
}

// A block function handles a group of N steps of a row part: the output pixels
// [u, u + N 8 kLanes), step n from the stored entries group_entry(j, n) on, in order or
// reversed (a mirrored part, whose entries run right to left). It decodes every step of
// the group before it interpolates any, so that the long chain from a step's positions to
// its windows overlaps the work of the step before.
template <bool Reversed>
constexpr int group_entry(int j, int n) {
  return j + (Reversed ? -n : n) * kStepPixels;
}

template <bool Reversed, int N>
[[gnu::always_inline]] inline void decode_group(const StoredRowArgs& row, int j, const Mirror& mirror,
                                                const Plane& src, int step, int max_d, int x_limit, Blocks (&b)[N],
                                                bool with_chroma = false) {
#pragma GCC unroll kGroup
  for (int n = 0; n < N; ++n) {
    const SourcePosition* entries = row.row.entries + group_entry<Reversed>(j, n);
    prefetch_entries<Reversed>(entries);
    decode(entries, mirror, src, step, max_d, x_limit, y_limit(src), with_chroma, b[n]);
  }
}

// GREY and YUYV -> GREY. A window spans 16 source pixels (16 bytes of GREY, 32 of YUYV).
template <Kind K, bool Reversed, int N>
void remap_blocks_single(const Plane& src, const StoredRowArgs& row, const Mirror& mirror, int u, int j) {
  constexpr int step = K == Kind::grey ? 1 : 2;
  Blocks b[N];
  decode_group<Reversed>(row, j, mirror, src, step, 14, src.width - 16, b);
#pragma GCC unroll kGroup
  for (int n = 0; n < N; ++n, u += kStepPixels) {
    if (b[n].w.ok == 0) {
      portable_span<K>(src, row, u, u + kStepPixels);
      continue;
    }
    const V out = interpolate_single<step, Reversed>(src, row, b[n]);
    if (b[n].w.all())
      store_lane_halves<Reversed>(row.dst + u, out);
    else
      store_some<K, Reversed>(src, row, u, b[n].w, out);
  }
}

// Four positions per lane (two in each of c0 and c1), as the BGR24 and the chroma blocks
// use them: x0 in 16-bit lanes 0-3 and y0 in 4-7 of D / DY == 1 / the fractions (scaled
// by 2^7); a lane fails when some D > max_d, some DY > 1, xmin > x_limit or y0 > y_limit.
struct Quads {
  Windows w;
  bool two_rows;
  V d;       // D in lanes 0-3
  V dy_one;  // DY == 1 in lanes 4-7
  V frac;    // fx in lanes 0-3, fy in 4-7, as they are
};

[[gnu::always_inline]] inline void decode_quads(V c0, V c1, const Plane& src, int step, int max_d, int x_limit,
                                                int y_limit, Quads& quads) {
  const V split = bytes(0, 1, 4, 5, 8, 9, 12, 13, 2, 3, 6, 7, 10, 11, 14, 15);
  const V whole = shuffle8(packs32(sar32<kBits>(c0), sar32<kBits>(c1)), split);
  const V mask = set32((1 << kBits) - 1);
  quads.frac = shuffle8(packs32(and_(c0, mask), and_(c1, mask)), split);
  const V y_lanes = words(0, 0, 0, 0, -1, -1, -1, -1);
  const V xs = or_(whole, y_lanes), ys = or_(whole, xor_(y_lanes, set8(-1)));
  const V xmin = lane_minimum(xs), ymin = lane_minimum(ys);
  window_offsets(xmin, ymin, src.stride, step, quads.w);
  // D (lanes 0-3) and DY (4-7) within their limits; xmin (0-3) and y0 (4-7) too.
  const V dd = blend16<0xF0>(sub16(xs, xmin), sub16(ys, ymin));
  const V ends = blend16<0xF0>(xmin, whole);
  const auto md = static_cast<short>(max_d), xl = static_cast<short>(x_limit), yl = static_cast<short>(y_limit);
  const V excess = or_(subs_u16(dd, words(md, md, md, md, 1, 1, 1, 1)), subs_u16(ends, words(xl, xl, xl, xl, yl, yl, yl, yl)));
  quads.w.ok = zero_lanes(excess);
  quads.d = dd;
  quads.dy_one = eq16(dd, words(-1, -1, -1, -1, 1, 1, 1, 1));
  quads.w.settle(quads.d, quads.dy_one);
  quads.two_rows = any(quads.dy_one);
}

// BGR24: blocks of eight output pixels, one per lane, whose taps lie in a 32-byte window
// (D = x0 - xmin in [0, 8]: 3 D + 5 < 32) of one or two source rows. The 24 channel
// values of a lane go in three vectors of 16-bit lanes, value 3 q + c being channel c of
// the lane's q-th output pixel; the patterns spread each pixel's D, fractions and DY
// (16-bit lane p of the decoded block) to its values.
struct BgrPattern {
  std::int8_t d[16];        // byte 2p twice: 3 D in both bytes of the pair index
  std::int8_t pixel[16];    // bytes 2p, 2p + 1
  std::int8_t channel[16];  // the channel's byte offset, then 3 more (the right tap's)
};

constexpr BgrPattern bgr_pattern(int vector, bool reversed) {
  BgrPattern pattern{};
  for (int s = 0; s < 8; ++s) {
    const int value = 8 * vector + s, q = value / 3, p = reversed ? 7 - q : q;
    pattern.d[2 * s] = static_cast<std::int8_t>(2 * p);
    pattern.d[2 * s + 1] = static_cast<std::int8_t>(2 * p);
    pattern.pixel[2 * s] = static_cast<std::int8_t>(2 * p);
    pattern.pixel[2 * s + 1] = static_cast<std::int8_t>(2 * p + 1);
    pattern.channel[2 * s] = static_cast<std::int8_t>(value % 3);
    pattern.channel[2 * s + 1] = static_cast<std::int8_t>(value % 3 + 3);
  }
  return pattern;
}

constexpr BgrPattern kBgrPatterns[2][3] = {{bgr_pattern(0, false), bgr_pattern(1, false), bgr_pattern(2, false)},
                                           {bgr_pattern(0, true), bgr_pattern(1, true), bgr_pattern(2, true)}};

[[gnu::always_inline]] inline V pattern(const std::int8_t* p) {
  return broadcast128(lane_load(p));
}

// Stores the 24 bytes of BGR24 of each fitting lane, its first 16 in `head` and the last 8
// in `tail`, and runs the other lanes through the portable kernel.
template <Kind K, bool Reversed>
[[gnu::always_inline]] inline void store_bgr(const Plane& src, const StoredRowArgs& row, int u, const Windows& w, V head,
                                             V tail) {
  alignas(64) std::uint8_t heads[16 * kLanes], tails[16 * kLanes];
  store8(heads, head);
  store8(tails, tail);
  for (int k = 0; k < kLanes; ++k) {
    const int first = lane_start<Reversed>(u, k);
    if (!w.fits(k)) {
      portable_span<K>(src, row, first, first + kLanePixels);
      continue;
    }
    std::uint8_t* dst = row.dst + 3 * first;
    std::memcpy(dst, heads + 16 * k, 16);
    std::memcpy(dst + 16, tails + 16 * k, 8);
  }
}

// The three value vectors of a BGR24 step, in levels.
template <bool Reversed, bool ThreeRows>
[[gnu::always_inline]] inline void bgr_values(const WindowRows& rows, const Blocks& b, V (&value)[3]) {
  const V d3 = add16(b.d, add16(b.d, b.d));  // below 2^8: a zero high byte
  TapIndex index[3];
  V fx[3], fy[3], dy_one[3];
#pragma GCC unroll 3
  for (int v = 0; v < 3; ++v) {
    const BgrPattern& p = kBgrPatterns[Reversed][v];
    const V pixel = pattern(p.pixel);
    // Pair indices into the window: 3 d + channel (left tap), + 3 (right tap).
    index[v] = tap_index(add8(shuffle8(d3, pattern(p.d)), pattern(p.channel)));
    fx[v] = shuffle8(b.fx, pixel);
    fy[v] = shuffle8(b.fy, pixel);
    dy_one[v] = shuffle8(b.dy_one, pixel);
  }
  interpolate_pairs<ThreeRows>(rows, index, fx, fy, dy_one, value);
  for (V& v : value) v = round_fine(v);
}

template <bool Reversed, int N>
void remap_blocks_bgr(const Plane& src, const StoredRowArgs& row, const Mirror& mirror, int u, int j) {
  Blocks b[N];
  // A window of 32 bytes from 3 xmin inside the row: xmin <= width - 11.
  decode_group<Reversed>(row, j, mirror, src, 3, 8, src.width - 11, b);
#pragma GCC unroll kGroup
  for (int n = 0; n < N; ++n, u += kStepPixels) {
    if (b[n].w.ok == 0) {
      portable_span<Kind::bgr>(src, row, u, u + kStepPixels);
      continue;
    }
    const WindowRows rows(src, b[n].w);
    prefetch_windows(rows, row.prefetch, 32);
    V value[3];
    if (b[n].two_rows)
      bgr_values<Reversed, true>(rows, b[n], value);
    else
      bgr_values<Reversed, false>(rows, b[n], value);
    // Per lane: the first 16 bytes of its 24, and the last 8.
    store_bgr<Kind::bgr, Reversed>(src, row, u, b[n].w, packus16(value[0], value[1]), packus16(value[2], value[2]));
  }
}

// Chroma positions of luma positions: x / 2 rounded half up (kernels.cpp), y as it is.
[[gnu::always_inline]] inline V chroma_of(V luma) { return blend32_odd(sar32<1>(add32(luma, set32(1))), luma); }

// One step of remap_blocks_yuyv() whose luma and chroma blocks all fit.
template <bool Reversed>
[[gnu::always_inline]] inline void yuyv_step(const Plane& src, const StoredRowArgs& row, const Blocks& b,
                                             const Quads& quads, int u) {
  const V luma = interpolate_single<2, Reversed>(src, row, b);
  // Values U0 V0 U1 V1 U2 V2 U3 V3 per lane: sample p's D, fx (lane p), fy, DY (lane 4+p).
  const V x_pick = bytes(0, 1, 0, 1, 2, 3, 2, 3, 4, 5, 4, 5, 6, 7, 6, 7);
  const V y_pick = add8(x_pick, set8(8));
  // Byte indices 4 d + 1 (U) or + 3 (V), the right tap 4 further.
  const V left = add8(shuffle8(shl16<2>(quads.d), x_pick), words(1, 3, 1, 3, 1, 3, 1, 3));
  const WindowRows rows(src, quads.w);
  prefetch_windows(rows, row.prefetch, 32);
  const V uv = interpolate<2>(rows, left, 4, shuffle8(quads.frac, x_pick), shl16<7>(shuffle8(quads.frac, y_pick)),
                              quads.two_rows, shuffle8(quads.dy_one, y_pick));
  V chroma = packus16(uv, uv);
  if constexpr (Reversed) chroma = shuffle8(chroma, bytes(6, 7, 4, 5, 2, 3, 0, 1, 8, 9, 10, 11, 12, 13, 14, 15));
  // Y0 U0 Y1 V0 .. per lane, 16 bytes = the lane's 8 pixels.
  store_lanes<Reversed>(row.dst + 2 * u, unpacklo8(luma, chroma));
}

// YUYV -> YUYV: the luma of 8 output pixels per lane as a GREY block, and the chroma of
// their 4 pairs, sited at the even pixels (kernels.cpp): U at byte 4m+1 and V at 4m+3 of
// chroma sample m, in 32-byte windows (D <= 6). Steps that do not fit whole go to the
// portable kernel.
template <bool Reversed, int N>
void remap_blocks_yuyv(const Plane& src, const StoredRowArgs& row, const Mirror& mirror, int u, int j) {
  Blocks luma[N];
  decode_group<Reversed>(row, j, mirror, src, 2, 14, src.width - 16, luma);
  Quads quads[N];
#pragma GCC unroll kGroup
  for (int n = 0; n < N; ++n) {
    V e0, e1;
    even_quads<Reversed>(luma[n].q, e0, e1);
    decode_quads(chroma_of(e0), chroma_of(e1), src, 4, 6, src.width / 2 - 8, y_limit(src), quads[n]);
  }
#pragma GCC unroll kGroup
  for (int n = 0; n < N; ++n, u += kStepPixels) {
    if (!luma[n].w.all() || !quads[n].w.all())
      portable_span<Kind::yuyv>(src, row, u, u + kStepPixels);
    else
      yuyv_step<Reversed>(src, row, luma[n], quads[n], u);
  }
}

// YUYV -> BGR24 fused: Y at each pixel's position, U and V at each pixel's chroma
// position (decoded with the luma's, in the same windows), all three with kPreciseBits = 6
// fractional bits, then OpenCV's BT.601 the way kernels.cpp's
// yuv_to_bgr() computes it, its 32-bit products as 16-bit multiplies and pmaddwd (at
// 1080p on AVX2 7.0 -> 6.4 ms against two pmulld per product).
constexpr int kCY = 1220542, kCUB = 2116026, kCUG = -409993, kCVG = -852492, kCVR = 1673527;

// c x in 2^-20 units for x with 6 fractional bits, the portable scaled():
// c (x >> 6) + (c (x & 63)) >> 6, which is floor(c x / 64). With c = 2^7 c1 + c0, c0 in
// [0, 127], that is 2 c1 x + floor(c0 x / 64): the second term is the high half of
// (4 x) (c0 2^8) (pmulhw, or pmulhuw for the luma, whose 4 x reaches 61184), and one
// pmaddwd of the pairs (x, that term) with (2 c1, 1) gives the sum in 32 bits, exactly:
// |2 x| < 2^15 and both factors of the high half fit 16 bits for x in [-2^13, 2^14).
// Where 2 c1 does not fit 16 bits (the U term of B) the pairs are (2 x, that term) and
// the weights (c1, 1).
// Pixels 0-3 of each lane (`low`) and 4-7 (`high`) as 32-bit lanes.
struct Wide {
  V low;
  V high;
};
template <int C, bool Unsigned = false>
[[gnu::always_inline]] inline Wide scaled(V x) {
  constexpr int c1 = C >> 7, c0 = C & 127;  // C >> 7 rounds down (C++20)
  static_assert(c1 >= -0x8000 && c1 < 0x8000);
  constexpr bool kDoubledFits = 2 * c1 >= -0x8000 && 2 * c1 < 0x8000;
  const V x4 = shl16<2>(x), c0_8 = set16(static_cast<short>(c0 << 8));
  const V small = Unsigned ? mulhi_u16(x4, c0_8) : mulhi16(x4, c0_8);
  const V a = kDoubledFits ? x : add16(x, x), k = set32(((kDoubledFits ? 2 * c1 : c1) & 0xFFFF) | 1 << 16);
  return {madd(unpacklo16(a, small), k), madd(unpackhi16(a, small), k)};
}

[[gnu::always_inline]] inline Wide operator+(const Wide& a, const Wide& b) {
  return {add32(a.low, b.low), add32(a.high, b.high)};
}

// The 8-bit channel (saturated) of every pixel, 16-bit lanes, from its 2^-20 sum.
[[gnu::always_inline]] inline V channel(const Wide& sum) { return packs32(sar32<20>(sum.low), sar32<20>(sum.high)); }

// B, G, R as 16-bit lanes from Y, U, V (6 fractional bits) as 16-bit lanes, the portable
// yuv_to_bgr() exactly: max(0, y - 2^10) is a saturating subtraction.
[[gnu::always_inline]] inline void bt601(V y, V u, V v, V& b, V& g, V& r) {
  Wide luma = scaled<kCY, true>(subs_u16(y, set16(16 << 6)));
  luma = luma + Wide{set32(1 << 19), set32(1 << 19)};
  u = sub16(u, set16(128 << 6));
  v = sub16(v, set16(128 << 6));
  b = channel(luma + scaled<kCUB>(u));
  g = channel(luma + scaled<kCVG>(v) + scaled<kCUG>(u));
  r = channel(luma + scaled<kCVR>(v));
}

// Per lane: the BGR24 bytes of its 8 pixels from B0..B7 G0..G7 (`bg`) and R0..R7 (`red`),
// pixel q of the output being lane pixel q (or 7 - q when Reversed).
struct BgrInterleave {
  std::int8_t head_bg[16], head_r[16], tail_bg[16], tail_r[16];
};

constexpr BgrInterleave bgr_interleave(bool reversed) {
  BgrInterleave order{};
  for (int byte = 0; byte < 24; ++byte) {
    const int q = byte / 3, c = byte % 3, p = reversed ? 7 - q : q;
    std::int8_t* bg = byte < 16 ? order.head_bg : order.tail_bg;
    std::int8_t* r = byte < 16 ? order.head_r : order.tail_r;
    const int at = byte < 16 ? byte : byte - 16;
    bg[at] = static_cast<std::int8_t>(c == 2 ? -1 : 8 * c + p);
    r[at] = static_cast<std::int8_t>(c == 2 ? p : -1);
  }
  for (int at = 8; at < 16; ++at) order.tail_bg[at] = order.tail_r[at] = -1;
  return order;
}

constexpr BgrInterleave kBgrInterleave[2] = {bgr_interleave(false), bgr_interleave(true)};

// 2^-7 levels rounded to 2^-6 (the portable sample_precise()).
[[gnu::always_inline]] inline V precise(V fine) { return rounding_shr16<1>(fine); }

// Y, U and V of a YUYV -> BGR24 step in 2^-7 levels, all from the luma's windows, V's pair
// indices derived from U's (for the chroma D' <= 6 the chroma taps lie within the
// window's samples 0-7).
template <bool ThreeRows>
[[gnu::always_inline]] inline void yuyv_values(const WindowRows& rows, const Blocks& b, V (&fine)[3]) {
  const V fx[3] = {b.fx, b.chroma_fx, b.chroma_fx}, fy[3] = {b.fy, b.fy, b.fy};
  const V dy_one[3] = {b.dy_one, b.dy_one, b.dy_one};
#if defined(DIVCAM_SPLIT_YUYV_WINDOWS)
  // From each window's Y bytes and its U, V bytes split apart (split_yuyv()): one shuffle
  // of 16 bytes per tap vector instead of taps32(). Y at byte D (the right tap 1 further),
  // U at 2 D' and V at 2 D' + 1 of the chroma bytes (2 further).
  constexpr int kRows = ThreeRows ? 3 : 2;
  const V y = pair_index(b.d, 1), u = pair_index(shl16<1>(b.chroma_d), 2), v = add16(u, set16(0x0101));
  V pairs[3][kRows];
#pragma GCC unroll 3
  for (int r = 0; r < kRows; ++r) {
    V luma, chroma;
    split_yuyv(rows.load32(r), luma, chroma);
    pairs[0][r] = shuffle8(luma, y);
    pairs[1][r] = shuffle8(chroma, u);
    pairs[2][r] = shuffle8(chroma, v);
  }
  lerp_pairs<ThreeRows>(pairs, fx, fy, dy_one, fine);
#else
  // Y at byte 2 D of the window (the right tap 2 further), U at 4 D' + 1 and V at
  // 4 D' + 3 (4 further).
  const V u = pair_index(add16(shl16<2>(b.chroma_d), set16(1)), 4);
  const TapIndex index[3] = {tap_index(pair_index(shl16<1>(b.d), 2)), tap_index(u), tap_index(add16(u, set16(0x0202)))};
  interpolate_pairs<ThreeRows>(rows, index, fx, fy, dy_one, fine);
#endif
}

// One step of remap_blocks_yuyv_bgr() whose blocks all fit.
template <bool Reversed>
[[gnu::always_inline]] inline void yuyv_bgr_step(const Plane& src, const StoredRowArgs& row, const Blocks& blocks,
                                                 int u) {
  const WindowRows rows(src, blocks.w);
  prefetch_windows(rows, row.prefetch, 32);
  V yuv[3];
  if (blocks.two_rows)
    yuyv_values<true>(rows, blocks, yuv);
  else
    yuyv_values<false>(rows, blocks, yuv);
  V b, g, r;
  bt601(precise(yuv[0]), precise(yuv[1]), precise(yuv[2]), b, g, r);
  const V bg = packus16(b, g);
  const V red = packus16(r, r);
  const BgrInterleave& order = kBgrInterleave[Reversed];
  const V head = or_(shuffle8(bg, pattern(order.head_bg)), shuffle8(red, pattern(order.head_r)));
  const V tail = or_(shuffle8(bg, pattern(order.tail_bg)), shuffle8(red, pattern(order.tail_r)));
  store_bgr<Kind::yuyv_bgr, Reversed>(src, row, u, blocks.w, head, tail);
}

template <bool Reversed, int N>
void remap_blocks_yuyv_bgr(const Plane& src, const StoredRowArgs& row, const Mirror& mirror, int u, int j) {
  Blocks b[N];
  decode_group<Reversed>(row, j, mirror, src, 2, 14, src.width - 16, b, true);
#pragma GCC unroll kGroup
  for (int n = 0; n < N; ++n, u += kStepPixels) {
    if (!b[n].w.all())
      portable_span<Kind::yuyv_bgr>(src, row, u, u + kStepPixels);
    else
      yuyv_bgr_step<Reversed>(src, row, b[n], u);
  }
}

// NV12 chroma: the UV plane's sample for output chroma (i, j) sits at the mean of the
// positions of output luma (2i, 2j) and (2i, 2j + 1), in chroma units (kernels.cpp):
// 4 samples per lane, U and V interleaved (step 2) in 16-byte windows (D <= 6).
// Chroma of luma pixels [u0, u1) (even, at most one step) through the portable kernel.
inline void portable_nv12_chroma(const Plane& uv, const StoredRow& top, const StoredRow& bottom, std::uint8_t* dst,
                                 std::uint8_t fill, int u0, int u1) {
  SourcePosition a[kStepPixels], b[kStepPixels];
  for (int u = u0; u < u1; ++u) {
    a[u - u0] = top.at(u);
    b[u - u0] = bottom.at(u);
  }
  remap_row_nv12_chroma<false>(uv, {a, u1 - u0, dst + u0, fill}, b);
}

// The positions of a step's even output pixels (even_quads()), lane pixels 0-3 in
// `half[0]` and 4-7 in `half[1]`.
template <bool Reversed>
[[gnu::always_inline]] inline void even_positions(const SourcePosition* entries, const Mirror& m, V (&half)[2]) {
  V q[4];
  load_step(entries, q);
  for (V& v : q) v = m(v);
  even_quads<Reversed>(q, half[0], half[1]);
}

template <bool Reversed>
void remap_blocks_nv12_chroma(const Plane& uv, const StoredRow& top, const StoredRow& bottom, const Mirror& top_mirror,
                              const Mirror& bottom_mirror, std::uint8_t* dst, std::uint8_t fill, int u, int j) {
  // x: (a + b + 2) / 4, y: (a + b - 2^8 + 2) / 4, rounded half up.
  const V offset = broadcast128(lane_ints(2, 2 - (1 << kBits), 2, 2 - (1 << kBits)));
  // Both luma positions must lie inside the luma plane (kernels.cpp): one just outside,
  // which a decentered map's mirror can give, would average with the other into an inside
  // chroma position.
  const int lx = (2 * uv.width - 1) << kBits, ly = (2 * uv.height - 1) << kBits;
  const V limit = broadcast128(lane_ints(lx, ly, lx, ly));
  V a_half[2], b_half[2], c[2], outside = set32(0);
  even_positions<Reversed>(top.entries + j, top_mirror, a_half);
  even_positions<Reversed>(bottom.entries + j, bottom_mirror, b_half);
  for (int half = 0; half < 2; ++half) {
    const V a = a_half[half], b = b_half[half];
    outside = or_(outside, or_(sub32(max_u32(a, limit), limit), sub32(max_u32(b, limit), limit)));
    c[half] = sar32<2>(add32(add32(a, b), offset));
  }
  if (zero_lanes(outside) != (1u << kLanes) - 1) {
    portable_nv12_chroma(uv, top, bottom, dst, fill, u, u + kStepPixels);
    return;
  }
  Quads quads;
  decode_quads(c[0], c[1], uv, 2, 6, uv.width - 8, y_limit(uv), quads);
  if (!quads.w.all()) {
    portable_nv12_chroma(uv, top, bottom, dst, fill, u, u + kStepPixels);
    return;
  }
  // Values U0 V0 U1 V1 U2 V2 U3 V3 per lane: sample p's D, fx (lane p), fy, DY (lane 4+p);
  // byte indices 2 d (U) or 2 d + 1 (V), the right tap 2 further.
  const V x_pick = bytes(0, 1, 0, 1, 2, 3, 2, 3, 4, 5, 4, 5, 6, 7, 6, 7);
  const V y_pick = add8(x_pick, set8(8));
  const V left = add8(shuffle8(shl16<1>(quads.d), x_pick),
                      words(0, 1, 0, 1, 0, 1, 0, 1));
  const WindowRows rows(uv, quads.w);
  const V value = interpolate<1>(rows, left, 2, shuffle8(quads.frac, x_pick), shl16<7>(shuffle8(quads.frac, y_pick)),
                                 quads.two_rows, shuffle8(quads.dy_one, y_pick));
  V out = packus16(value, value);
  if constexpr (Reversed) out = shuffle8(out, bytes(6, 7, 4, 5, 2, 3, 0, 1, 8, 9, 10, 11, 12, 13, 14, 15));
  store_lane_halves<Reversed>(dst + u, out);
}

// The steps of one part of a stored row from u on, up to `end`, in groups of `Group`
// steps while they fit, then one by one: block(reversed, steps, u, j) with `steps` the
// group's size as a type and j the first of the entries the group's first step reads.
// Returns where the steps stopped.
template <bool Mirrored, int Group, class Block>
int steps(const StoredRow& r, int u, int end, const Block& block) {
  const auto first_entry = [&](int step_u) { return (Mirrored ? r.mirror_u + 1 - kStepPixels - step_u : step_u) - r.base; };
  if constexpr (Group > 1)
    for (; u + Group * kStepPixels <= end; u += Group * kStepPixels)
      block(std::bool_constant<Mirrored>{}, std::integral_constant<int, Group>{}, u, first_entry(u));
  for (; u + kStepPixels <= end; u += kStepPixels)
    block(std::bool_constant<Mirrored>{}, std::integral_constant<int, 1>{}, u, first_entry(u));
  return u;
}

// Steps over the two parts of a stored row, span(u0, u1) for the pixels no step covers.
// `split` is where the second part's steps start (r.split or later).
template <int Group, class Block, class Span>
void drive(const StoredRow& r, int split, const Block& block, const Span& span) {
  if (r.mirrored_first) {
    span(steps<true, Group>(r, 0, r.split, block), split);
    span(steps<false, Group>(r, split, r.width, block), r.width);
  } else {
    span(steps<false, Group>(r, 0, r.split, block), split);
    span(steps<true, Group>(r, split, r.width, block), r.width);
  }
}

void remap_nv12_chroma(const Plane& uv, const StoredRow& top, const StoredRow& bottom, std::uint8_t* dst,
                       std::uint8_t fill) {
  const auto portable = [&](int u0, int u1) { portable_nv12_chroma(uv, top, bottom, dst, fill, u0, u1); };
  if (uv.stride > 32767 || uv.width < 8 || uv.height < 3) {
    for (int u = 0; u < top.width; u += kStepPixels) portable(u, std::min(u + kStepPixels, top.width));
    return;
  }
  const Mirror mirrors[2][2] = {{mirror_of(top, false), mirror_of(bottom, false)},
                                {mirror_of(top, true), mirror_of(bottom, true)}};
  drive<1>(top, (top.split + 1) & ~1,  // chroma pairs stay whole
        [&](auto reversed, auto, int u, int j) {
          constexpr bool kReversed = decltype(reversed)::value;
          remap_blocks_nv12_chroma<kReversed>(uv, top, bottom, mirrors[kReversed][0], mirrors[kReversed][1], dst, fill,
                                              u, j);
        },
        portable);
}

// The two parts of a stored row, step by step.
template <Kind K>
void remap_row(const Plane& src, const StoredRowArgs& row) {
  const StoredRow& r = row.row;
  const auto span = [&](int u0, int u1) { portable_span<K>(src, row, u0, u1); };
  // Window offsets are 16-bit products; every window needs 16 source pixels and three
  // source rows.
  if (src.stride > 32767 || src.width < 16 || src.height < 3) {
    for (int u = 0; u < r.width; u += kStepPixels) span(u, std::min(u + kStepPixels, r.width));
    return;
  }
  const Mirror mirrors[2] = {mirror_of(r, false), mirror_of(r, true)};
  // YUYV output keeps its pixel pairs whole: the second part starts at an even pixel.
  drive<kGroup>(r, K == Kind::yuyv ? (r.split + 1) & ~1 : r.split,
        [&](auto reversed, auto count, int u, int j) {
          constexpr bool kReversed = decltype(reversed)::value;
          constexpr int kSteps = decltype(count)::value;
          const Mirror& m = mirrors[kReversed];
          if constexpr (K == Kind::grey || K == Kind::yuyv_grey) remap_blocks_single<K, kReversed, kSteps>(src, row, m, u, j);
          if constexpr (K == Kind::bgr) remap_blocks_bgr<kReversed, kSteps>(src, row, m, u, j);
          if constexpr (K == Kind::yuyv) remap_blocks_yuyv<kReversed, kSteps>(src, row, m, u, j);
          if constexpr (K == Kind::yuyv_bgr) remap_blocks_yuyv_bgr<kReversed, kSteps>(src, row, m, u, j);
        },
        span);
}

StoredRowKernel kernel_for(image::PixelFormat source, image::PixelFormat output) {
  using image::PixelFormat;
  if (source == PixelFormat::GREY && output == PixelFormat::GREY) return remap_row<Kind::grey>;
  if (source == PixelFormat::YUYV && output == PixelFormat::GREY) return remap_row<Kind::yuyv_grey>;
  if (source == PixelFormat::BGR24 && output == PixelFormat::BGR24) return remap_row<Kind::bgr>;
  if (source == PixelFormat::YUYV && output == PixelFormat::YUYV) return remap_row<Kind::yuyv>;
  if (source == PixelFormat::YUYV && output == PixelFormat::BGR24) return remap_row<Kind::yuyv_bgr>;
  return nullptr;
}
