#include "divcam/remap/remap.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include "divcam/core/error.hpp"
#include "kernels.hpp"

namespace divcam::remap {
namespace {

using image::PixelFormat;
using detail::Plane;
using detail::RowArgs;
using detail::RowKernel;

struct Conversion {
  PixelFormat source;
  PixelFormat output;
  RowKernel bilinear;  // nullptr for NV12, which has its own row loop
  RowKernel nearest;
};

constexpr Conversion kConversions[] = {
    {PixelFormat::GREY, PixelFormat::GREY, detail::remap_row_packed<1, 1, false>,
     detail::remap_row_packed<1, 1, true>},
    {PixelFormat::BGR24, PixelFormat::BGR24, detail::remap_row_packed<3, 3, false>,
     detail::remap_row_packed<3, 3, true>},
    {PixelFormat::YUYV, PixelFormat::YUYV, detail::remap_row_yuyv<false>, detail::remap_row_yuyv<true>},
    {PixelFormat::YUYV, PixelFormat::GREY, detail::remap_row_packed<1, 2, false>,
     detail::remap_row_packed<1, 2, true>},
    {PixelFormat::YUYV, PixelFormat::BGR24, detail::remap_row_yuyv_to_bgr<false>,
     detail::remap_row_yuyv_to_bgr<true>},
    {PixelFormat::NV12, PixelFormat::NV12, nullptr, nullptr},
};

const Conversion* find_conversion(PixelFormat source, PixelFormat output) {
  for (const auto& c : kConversions)
    if (c.source == source && c.output == output) return &c;
  return nullptr;
}

// "GREY->GREY, BGR24->BGR24, ...": every conversion of kConversions.
std::string conversion_names() {
  std::string out;
  for (const auto& c : kConversions)
    out += (out.empty() ? "" : ", ") + std::string(image::name(c.source)) + "->" + std::string(image::name(c.output));
  return out;
}

std::string size_text(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

void check(const UndistortMap& map, const image::FrameView& source, const OutputImage& output) {
  if (!supported(source.format, output.format))
    throw Error("remap cannot convert " + std::string(image::name(source.format)) + " to " +
                std::string(image::name(output.format)) +
                " (supported: " + conversion_names() + ")");
  if (source.width != map.source_width() || source.height != map.source_height())
    throw Error("the source frame is " + size_text(source.width, source.height) +
                ", the undistortion map was built for " +
                size_text(map.source_width(), map.source_height()));
  const bool chroma_pairs = image::needs_even_width(source.format);
  if (chroma_pairs && source.width < 4)
    throw Error(std::string(image::name(source.format)) + " sources must be at least 4 pixels wide");
  if (chroma_pairs && source.width % 2 != 0)
    throw Error(std::string(image::name(source.format)) + " needs an even width, got " +
                std::to_string(source.width));
  if (image::needs_even_height(source.format) && (source.height % 2 != 0 || source.height < 4))
    throw Error(std::string(image::name(source.format)) + " sources need an even height of at least 4, got " +
                std::to_string(source.height));
  const bool out_even = image::needs_even_width(output.format);
  if (out_even && map.width() % 2 != 0)
    throw Error(std::string(image::name(output.format)) + " output needs an even width, got " +
                std::to_string(map.width()));
  if (image::needs_even_height(output.format) && map.height() % 2 != 0)
    throw Error(std::string(image::name(output.format)) + " output needs an even height, got " +
                std::to_string(map.height()));
  if (source.stride < image::min_stride(source.format, source.width) ||
      source.data.size() < image::frame_bytes(source.format, source.width, source.height, source.stride))
    throw Error("the source frame holds " + std::to_string(source.data.size()) + " bytes with stride " +
                std::to_string(source.stride) + ", " + std::string(image::name(source.format)) + " " +
                size_text(source.width, source.height) + " needs " +
                std::to_string(image::frame_bytes(source.format, source.width, source.height,
                                                  std::max(source.stride, image::min_stride(source.format, source.width)))));
  const std::size_t min_stride = image::min_stride(output.format, map.width());
  if (output.stride < min_stride)
    throw Error("output stride " + std::to_string(output.stride) + " is below the minimum " +
                std::to_string(min_stride) + " for " + std::string(image::name(output.format)) + " " +
                size_text(map.width(), map.height()));
  // The last row needs only its own pixels, not a whole stride.
  const std::size_t rows = output.format == PixelFormat::NV12 ? map.height() * 3 / 2 : map.height();
  const std::size_t need = (rows - 1) * output.stride + min_stride;
  if (output.data.size() < need)
    throw Error("the output buffer holds " + std::to_string(output.data.size()) + " bytes, " +
                std::string(image::name(output.format)) + " " + size_text(map.width(), map.height()) +
                " with stride " + std::to_string(output.stride) + " needs " + std::to_string(need));
}

// Rows are visited in mirror pairs (unit k, then units-1-k) so that both users of a
// quadrant LUT row run while it is in cache.
int mirror_pair_order(int k, int units) { return k % 2 == 0 ? k / 2 : units - 1 - k / 2; }

template <class UnitFn>
void for_each_unit(int units, ThreadPool* pool, const UnitFn& fn) {
  const auto band = [&](int k0, int k1) {
    for (int k = k0; k < k1; ++k) fn(mirror_pair_order(k, units));
  };
  const int workers = pool ? pool->threads() : 1;
  if (workers == 1 || units < 2) {
    band(0, units);
    return;
  }
  // Several bands per worker balance uneven rows (e.g. the invalid border of `fit`).
  const int bands = std::min(units, 4 * workers);
  pool->run(bands, [&](int b) {
    band(static_cast<int>(static_cast<long>(units) * b / bands),
         static_cast<int>(static_cast<long>(units) * (b + 1) / bands));
  });
}

std::vector<SourcePosition>& scratch(int which, int width) {
  thread_local std::vector<SourcePosition> buffers[2];
  auto& b = buffers[which];
  if (b.size() < static_cast<std::size_t>(width)) b.resize(static_cast<std::size_t>(width));
  return b;
}

}  // namespace

bool supported(PixelFormat source, PixelFormat output) { return find_conversion(source, output) != nullptr; }

std::vector<PixelFormat> output_formats() {
  std::vector<PixelFormat> out;
  for (const auto& c : kConversions)
    if (std::find(out.begin(), out.end(), c.output) == out.end()) out.push_back(c.output);
  return out;
}

void remap(const UndistortMap& map, const image::FrameView& source, const OutputImage& output,
           const RemapOptions& options) {
  check(map, source, output);
  const Conversion& conversion = *find_conversion(source.format, output.format);
  const bool nearest = options.interpolation == Interpolation::nearest;
  const Plane src{source.data.data(), source.stride, source.width, source.height};
  const int width = map.width();
  const detail::StoredRowKernel accelerated =
      nearest ? nullptr
              : detail::accelerated_bilinear(source.format == PixelFormat::NV12 ? PixelFormat::GREY : source.format,
                                             source.format == PixelFormat::NV12 ? PixelFormat::GREY : output.format,
                                             options.kernels);
  // One output row of a packed plane: an accelerated kernel reads the stored row, a
  // portable one the row of positions.
  const auto write_row = [&](RowKernel portable, int v, std::uint8_t* dst, std::ptrdiff_t ahead) {
    if (accelerated)
      accelerated(src, {map.stored_row(v), dst, options.fill, ahead});
    else
      portable(src, {map.row(v, scratch(0, width).data()), width, dst, options.fill, ahead});
  };

  if (output.format == PixelFormat::NV12) {
    const RowKernel luma = nearest ? detail::remap_row_packed<1, 1, true> : detail::remap_row_packed<1, 1, false>;
    const auto chroma = nearest ? detail::remap_row_nv12_chroma<true> : detail::remap_row_nv12_chroma<false>;
    const detail::Nv12ChromaKernel fast_chroma = nearest ? nullptr : detail::accelerated_nv12_chroma(options.kernels);
    const Plane uv{source.data.data() + source.stride * source.height, source.stride, source.width / 2,
                   source.height / 2};
    std::uint8_t* uv_out = output.data.data() + output.stride * map.height();
    for_each_unit(map.height() / 2, options.pool, [&](int j) {
      std::uint8_t* y_out = output.data.data() + output.stride * (2 * j);
      write_row(luma, 2 * j, y_out, 0);
      write_row(luma, 2 * j + 1, y_out + output.stride, 0);
      if (fast_chroma) {
        fast_chroma(uv, map.stored_row(2 * j), map.stored_row(2 * j + 1), uv_out + output.stride * j, options.fill);
        return;
      }
      const SourcePosition* top = map.row(2 * j, scratch(0, width).data());
      const SourcePosition* bottom = map.row(2 * j + 1, scratch(1, width).data());
      chroma(uv, {top, width, uv_out + output.stride * j, options.fill}, bottom);
    });
    return;
  }

  const RowKernel kernel = nearest ? conversion.nearest : conversion.bilinear;
  const auto stride = static_cast<std::ptrdiff_t>(source.stride);
  for_each_unit(map.height(), options.pool, [&](int v) {
    // Mirror-pair order: the next top-half row is v+1 (one source row down), the next
    // bottom-half row H-2-v (one up); prefetch beyond the lower tap row.
    const std::ptrdiff_t ahead = 2 * v < map.height() ? 2 * stride : -stride;
    write_row(kernel, v, output.data.data() + output.stride * v, ahead);
  });
}

void remap(const UndistortMap& map, const image::FrameView& source, PixelFormat format,
           image::Frame& output, const RemapOptions& options) {
  if (!supported(source.format, format))  // before reset(), which may throw less clearly
    check(map, source, {format, {}, 0});
  output.reset(format, map.width(), map.height());
  remap(map, source, {format, output.bytes(), output.stride()}, options);
}

}  // namespace divcam::remap
