#include "divcam/record/foxglove_image.hpp"

#include <string>

#include "divcam/core/error.hpp"
#include "foxglove_descriptors.hpp"
#include "frame_check.hpp"
#include "image_encodings.hpp"
#include "protobuf_wire.hpp"
#include "wire.hpp"

namespace divcam::record {
namespace {

constexpr std::int64_t kNsPerSecond = 1'000'000'000;

std::int64_t decode_timestamp(std::span<const std::uint8_t> bytes) {
  std::int64_t seconds = 0;
  std::int64_t nanos = 0;
  protobuf::Decoder d(bytes);
  for (protobuf::Field f; d.next(f);) {
    if (f.type != protobuf::varint) continue;
    if (f.number == 1) seconds = static_cast<std::int64_t>(f.value);
    if (f.number == 2) nanos = static_cast<std::int32_t>(f.value);
  }
  constexpr std::int64_t kMaxSeconds = INT64_MAX / kNsPerSecond - 1;
  if (seconds < 0 || seconds > kMaxSeconds || nanos < 0 || nanos >= kNsPerSecond)
    throw Error("timestamp " + std::to_string(seconds) + " s " + std::to_string(nanos) +
                " ns is outside 1970..2262 or has nanos outside 0..999999999");
  return seconds * kNsPerSecond + nanos;
}

std::string text(std::span<const std::uint8_t> bytes) { return {bytes.begin(), bytes.end()}; }

// The field (name, number) when it has the wrong wire type: a schema that is not Foxglove's.
void expect_type(const protobuf::Field& f, protobuf::WireType type, std::string_view message, std::string_view name) {
  if (f.type != type)
    throw Error(std::string(message) + " field " + std::string(name) + " (" + std::to_string(f.number) +
                ") has wire type " + std::to_string(f.type) + ", expected " + std::to_string(type));
}

// Calls on_field for every field of `message` in wire order; throws divcam::Error naming
// the message when the wire format is malformed.
template <typename OnField>
void read_fields(std::span<const std::uint8_t> message, std::string_view name, OnField on_field) {
  try {
    protobuf::Decoder d(message);
    for (protobuf::Field f; d.next(f);) on_field(f);
  } catch (const wire::Malformed& e) {
    throw Error(std::string(name) + " message is malformed: " + e.what());
  }
}

}  // namespace

std::span<const std::uint8_t> raw_image_schema() { return raw_image_descriptor_set(); }
std::span<const std::uint8_t> compressed_image_schema() { return compressed_image_descriptor_set(); }

std::optional<std::string_view> raw_image_encoding(const image::FrameView& frame) {
  return written_encoding(frame, EncodingNames::foxglove);
}

void encode_image_prefix(const image::FrameView& frame, std::int64_t timestamp_ns, std::string_view frame_id,
                         std::vector<std::uint8_t>& out) {
  out.clear();
  protobuf::Encoder e(out);
  e.timestamp_field(1, timestamp_ns);
  if (image::is_compressed(frame.format)) {
    e.string_field(4, frame_id);
    e.string_field(3, "jpeg");
    e.length_prefix(2, frame.data.size());
    return;
  }
  const auto encoding = raw_image_encoding(frame);
  if (!encoding)
    throw Error(std::string(image::name(frame.format)) + " has no foxglove.RawImage encoding");
  e.string_field(7, frame_id);
  e.fixed32_field(2, static_cast<std::uint32_t>(frame.width));
  e.fixed32_field(3, static_cast<std::uint32_t>(frame.height));
  e.string_field(4, *encoding);
  e.fixed32_field(5, static_cast<std::uint32_t>(frame.stride));
  e.length_prefix(6, frame.data.size());
}

ImageMessage decode_raw_image(std::span<const std::uint8_t> message) {
  std::uint32_t width = 0, height = 0, step = 0;
  std::string encoding;
  std::span<const std::uint8_t> data;
  ImageMessage out;
  read_fields(message, "RawImage", [&](const protobuf::Field& f) {
    using enum protobuf::WireType;
    switch (f.number) {
      case 1:
        expect_type(f, length_delimited, "RawImage", "timestamp");
        out.timestamp_ns = decode_timestamp(f.bytes);
        break;
      case 2: expect_type(f, fixed32, "RawImage", "width"); width = static_cast<std::uint32_t>(f.value); break;
      case 3: expect_type(f, fixed32, "RawImage", "height"); height = static_cast<std::uint32_t>(f.value); break;
      case 4: expect_type(f, length_delimited, "RawImage", "encoding"); encoding = text(f.bytes); break;
      case 5: expect_type(f, fixed32, "RawImage", "step"); step = static_cast<std::uint32_t>(f.value); break;
      case 6: expect_type(f, length_delimited, "RawImage", "data"); data = f.bytes; break;
      default: break;  // frame_id and fields of later schema versions
    }
  });
  const auto& known = image_encoding(encoding, "RawImage");
  out.view = checked_frame_view(known.format, width, height, step, data, "RawImage '" + encoding + "'");
  out.red_blue_swapped = known.red_blue_swapped;
  return out;
}

ImageMessage decode_compressed_image(std::span<const std::uint8_t> message,
                                     std::optional<ImageSize> headerless_size) {
  std::string format;
  std::span<const std::uint8_t> data;
  ImageMessage out;
  read_fields(message, "CompressedImage", [&](const protobuf::Field& f) {
    using enum protobuf::WireType;
    switch (f.number) {
      case 1:
        expect_type(f, length_delimited, "CompressedImage", "timestamp");
        out.timestamp_ns = decode_timestamp(f.bytes);
        break;
      case 2: expect_type(f, length_delimited, "CompressedImage", "data"); data = f.bytes; break;
      case 3: expect_type(f, length_delimited, "CompressedImage", "format"); format = text(f.bytes); break;
      default: break;  // frame_id and fields of later schema versions
    }
  });
  out.view = jpeg_view(format, data, headerless_size, "CompressedImage");
  return out;
}

}  // namespace divcam::record
