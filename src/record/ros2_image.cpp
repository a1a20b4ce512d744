#include "divcam/record/ros2_image.hpp"

#include <string>

#include "cdr.hpp"
#include "divcam/core/error.hpp"
#include "frame_check.hpp"
#include "image_encodings.hpp"
#include "wire.hpp"

namespace divcam::record {
namespace {

constexpr std::int64_t kNsPerSecond = 1'000'000'000;
constexpr std::string_view kWhat = "sensor_msgs/msg/Image";
constexpr std::string_view kCompressedWhat = "sensor_msgs/msg/CompressedImage";

constexpr std::string_view kHeaderDefinitions =
    "================================================================================\n"
    "MSG: std_msgs/Header\n"
    "builtin_interfaces/Time stamp\n"
    "string frame_id\n"
    "================================================================================\n"
    "MSG: builtin_interfaces/Time\n"
    "int32 sec\n"
    "uint32 nanosec\n";

void encode_header(cdr::Encoder& e, std::int64_t timestamp_ns, std::string_view frame_id) {
  if (timestamp_ns < 0 || timestamp_ns / kNsPerSecond > INT32_MAX)
    throw Error("the time " + std::to_string(timestamp_ns) + " ns is outside a ROS 2 stamp's 0 .. 2^31 s");
  e.u32(static_cast<std::uint32_t>(timestamp_ns / kNsPerSecond));  // stamp.sec (int32)
  e.u32(static_cast<std::uint32_t>(timestamp_ns % kNsPerSecond));  // stamp.nanosec
  e.string(frame_id);
}

// std_msgs/Header: the stamp as the capture time (none when 0, a stamp never set).
std::optional<std::int64_t> decode_header(cdr::Decoder& d, std::string_view what) {
  const std::int32_t sec = d.i32();
  const std::uint32_t nanosec = d.u32();
  d.string();  // frame_id
  if (sec < 0) throw Error(std::string(what) + " stamp.sec " + std::to_string(sec) + " is negative");
  if (nanosec >= kNsPerSecond)
    throw Error(std::string(what) + " stamp.nanosec " + std::to_string(nanosec) + " is not below 1000000000");
  if (sec == 0 && nanosec == 0) return std::nullopt;
  return std::int64_t{sec} * kNsPerSecond + nanosec;
}

// Runs `read` over the message's CDR; a message cut short or of another encapsulation is
// an Error naming `what`.
template <typename Read>
void read_cdr(std::span<const std::uint8_t> message, std::string_view what, Read read) {
  try {
    cdr::Decoder d(message);
    read(d);
  } catch (const wire::Malformed& e) {
    throw Error(std::string(what) + " message is malformed: " + e.what());
  }
}

}  // namespace

std::string_view ros2_image_schema() {
  static const std::string text = "std_msgs/Header header\n"
                                  "uint32 height\n"
                                  "uint32 width\n"
                                  "string encoding\n"
                                  "uint8 is_bigendian\n"
                                  "uint32 step\n"
                                  "uint8[] data\n" +
                                  std::string(kHeaderDefinitions);
  return text;
}

std::string_view ros2_compressed_image_schema() {
  static const std::string text =
      "std_msgs/Header header\n"
      "string format\n"
      "uint8[] data\n" +
      std::string(kHeaderDefinitions);
  return text;
}

std::optional<std::string_view> ros2_image_encoding(const image::FrameView& frame) {
  return written_encoding(frame, EncodingNames::ros);
}

void encode_ros2_image_prefix(const image::FrameView& frame, std::int64_t timestamp_ns, std::string_view frame_id,
                              std::vector<std::uint8_t>& out) {
  cdr::Encoder e(out);
  if (image::is_compressed(frame.format)) {
    encode_header(e, timestamp_ns, frame_id);
    e.string("jpeg");
    e.u32(static_cast<std::uint32_t>(frame.data.size()));
    return;
  }
  const auto encoding = ros2_image_encoding(frame);
  if (!encoding) throw Error(std::string(image::name(frame.format)) + " has no sensor_msgs/msg/Image encoding");
  encode_header(e, timestamp_ns, frame_id);
  e.u32(static_cast<std::uint32_t>(frame.height));
  e.u32(static_cast<std::uint32_t>(frame.width));
  e.string(*encoding);
  e.u8(0);  // is_bigendian: every encoding written has 8-bit samples
  e.u32(static_cast<std::uint32_t>(frame.stride));
  e.u32(static_cast<std::uint32_t>(frame.data.size()));
}

ImageMessage decode_ros2_image(std::span<const std::uint8_t> message) {
  ImageMessage out;
  std::uint32_t height = 0, width = 0, step = 0;
  std::string encoding;
  std::span<const std::uint8_t> data;
  read_cdr(message, kWhat, [&](cdr::Decoder& d) {
    out.timestamp_ns = decode_header(d, kWhat);
    height = d.u32();
    width = d.u32();
    encoding = d.string();
    d.u8();  // is_bigendian: no encoding read has samples wider than a byte
    step = d.u32();
    data = d.bytes();
  });
  const auto& known = image_encoding(encoding, kWhat);
  out.view = checked_frame_view(known.format, width, height, step, data, std::string(kWhat) + " '" + encoding + "'");
  out.red_blue_swapped = known.red_blue_swapped;
  return out;
}

ImageMessage decode_ros2_compressed_image(std::span<const std::uint8_t> message,
                                          std::optional<ImageSize> headerless_size) {
  ImageMessage out;
  std::string format;
  std::span<const std::uint8_t> data;
  read_cdr(message, kCompressedWhat, [&](cdr::Decoder& d) {
    out.timestamp_ns = decode_header(d, kCompressedWhat);
    format = d.string();
    data = d.bytes();
  });
  out.view = jpeg_view(format, data, headerless_size, kCompressedWhat);
  return out;
}

}  // namespace divcam::record
