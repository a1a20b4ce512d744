#include "divcam/record/foxglove_calibration.hpp"

#include "foxglove_descriptors.hpp"
#include "protobuf_wire.hpp"

namespace divcam::record {

std::span<const std::uint8_t> camera_calibration_schema() { return camera_calibration_descriptor_set(); }

void encode_camera_calibration(const CameraCalibration& calibration, std::int64_t timestamp_ns,
                               std::string_view frame_id, std::vector<std::uint8_t>& out) {
  out.clear();
  protobuf::Encoder e(out);
  e.timestamp_field(1, timestamp_ns);
  e.string_field(9, frame_id);
  e.fixed32_field(2, calibration.width);
  e.fixed32_field(3, calibration.height);
  e.string_field(4, calibration.distortion_model);
  e.packed_doubles_field(5, calibration.D);
  e.packed_doubles_field(6, calibration.K);
  e.packed_doubles_field(7, calibration.R);
  e.packed_doubles_field(8, calibration.P);
}

}  // namespace divcam::record
