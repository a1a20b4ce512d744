// The lens as foxglove.CameraCalibration (protobuf, the schema data a FileDescriptorSet of
// src/record/proto/foxglove/CameraCalibration.proto): the pinhole camera and distortion
// model that ROS's camera_info and Foxglove's image panel use to project into the frames.
//
//   timestamp 1 (google.protobuf.Timestamp), frame_id 9, width 2, height 3 (fixed32),
//   distortion_model 4, D 5, K 6 (3x3), R 7 (3x3), P 8 (3x4), all packed doubles,
//   row-major
//
// docs/recording-format.md describes the recording around it.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace divcam::record {

inline constexpr std::string_view kCameraCalibrationSchemaName = "foxglove.CameraCalibration";
inline constexpr std::string_view kCameraInfoTopic = "/divcam/camera_info";

struct CameraCalibration {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::string distortion_model;  // "plumb_bob", "rational_polynomial", ...
  std::vector<double> D;         // in the model's order
  std::array<double, 9> K{};
  std::array<double, 9> R{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<double, 12> P{};
};

// The Schema record data: a serialized google.protobuf.FileDescriptorSet.
std::span<const std::uint8_t> camera_calibration_schema();

// The message; `timestamp_ns` (>= 0) is the time it holds from. Replaces `out`.
void encode_camera_calibration(const CameraCalibration& calibration, std::int64_t timestamp_ns,
                               std::string_view frame_id, std::vector<std::uint8_t>& out);

}  // namespace divcam::record
