// The FileDescriptorSets (google/protobuf/descriptor.proto, serialized) of the Foxglove
// schemas divcam writes: the Schema record data of a protobuf channel, as the MCAP spec's
// well-known `protobuf` schema encoding asks. Generated at build time by protoc from
// proto/foxglove/*.proto (with google/protobuf/timestamp.proto, which they import).
#pragma once

#include <cstdint>
#include <span>

namespace divcam::record {

std::span<const std::uint8_t> raw_image_descriptor_set();
std::span<const std::uint8_t> compressed_image_descriptor_set();
std::span<const std::uint8_t> camera_calibration_descriptor_set();

}  // namespace divcam::record
