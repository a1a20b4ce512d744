// libcamera: enumeration works, and opening a camera that is not there is a clear error
// (this suite runs on machines without cameras; with one, the open test checks more).
#include <gtest/gtest.h>

#include "divcam/capture/frame_source.hpp"
#include "divcam/capture/libcamera_source.hpp"
#include "divcam/core/error.hpp"

namespace divcam::capture {
namespace {

TEST(Libcamera, EnumeratesCamerasWithIdsAndFormats) {
  const auto cameras = list_libcamera_cameras();
  for (const auto& camera : cameras) {
    EXPECT_FALSE(camera.id.empty());
    EXPECT_FALSE(camera.formats.empty()) << camera.id;
  }
  // Twice in one process: the shared CameraManager is reused (libcamera forbids two).
  EXPECT_EQ(list_libcamera_cameras().size(), cameras.size());
}

TEST(Libcamera, OpeningAMissingCameraSaysSo) {
  const auto count = list_libcamera_cameras().size();
  LibcameraOptions options;
  options.camera = std::to_string(count);  // one past the last
  try {
    LibcameraSource source(options);
    FAIL() << "opened camera index " << count << " of " << count;
  } catch (const Error& e) {
    const std::string message = e.what();
    if (count == 0) {
      EXPECT_NE(message.find("no libcamera camera found"), std::string::npos) << message;
    } else {
      EXPECT_NE(message.find("out of range"), std::string::npos) << message;
    }
  }
  options.camera = "no-such-camera";
  EXPECT_THROW(LibcameraSource{options}, Error);
  EXPECT_THROW(open_libcamera_source("libcamera:no-such-camera", {}), Error);
}

TEST(Libcamera, StreamsFromTheFirstCameraWhenThereIsOne) {
  if (list_libcamera_cameras().empty()) GTEST_SKIP() << "libcamera finds no camera on this machine";
  auto source = open_libcamera_source("libcamera:0", {});
  image::Frame frame;
  int frames = 0;
  for (int i = 0; i < 50 && frames < 5; ++i)
    if (source->read(frame, std::chrono::milliseconds(200)) == ReadStatus::frame) ++frames;
  EXPECT_EQ(frames, 5);
  EXPECT_EQ(frame.width(), source->info().width);
}

}  // namespace
}  // namespace divcam::capture
