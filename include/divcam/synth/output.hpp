// Writing synthetic frames: still images (anything cv::imwrite writes: .png, .jpg, ...),
// videos (what cv::VideoWriter writes: .avi, .mp4, .mkv) and raw frames (.raw: the bytes of
// each frame in a pixel format, back to back), each with its JSON truth file beside it.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "divcam/image/frame.hpp"
#include "divcam/synth/sequence.hpp"

namespace divcam::synth {

// The image as a camera delivering `format` would: encoded by image::from_mat (chroma
// subsampling, JPEG) and decoded back to the image's channels.
cv::Mat through_format(const cv::Mat& image, image::PixelFormat format, int jpeg_quality = 90);

// "b.png" -> "b.json"; "frames_%04d.png" with index 3 -> "frames_0003.json".
std::string truth_path(const std::string& output, std::optional<int> index = std::nullopt);

class FrameWriter {
 public:
  // Opens `path` for `frames` frames of `width` x `height` (colour or grey) at `fps`. Image
  // outputs of more than one frame need a printf pattern such as "b_%04d.png". For .raw
  // outputs, `format` is the frames' pixel format; for the others it is simulated
  // (through_format). Throws divcam::Error for an unknown extension or an unopenable file.
  FrameWriter(std::string path, int frames, int width, int height, bool colour, double fps,
              std::optional<image::PixelFormat> format = std::nullopt);
  ~FrameWriter();
  FrameWriter(const FrameWriter&) = delete;
  FrameWriter& operator=(const FrameWriter&) = delete;

  // Writes the image and records (or, for images, writes) its truth. Frames of more than
  // 8 bits (CV_16U) go only to .png and .tiff images (the other writers would clip them to
  // 8 bits); anything else throws divcam::Error.
  void write(const SynthFrame& frame);
  // Writes the truth of a video or raw output and closes it (also done by the destructor,
  // which does not throw).
  void close();
  // The files written so far.
  const std::vector<std::string>& files() const { return files_; }

 private:
  struct Video;
  enum class Kind { image, video, raw };
  std::string path_;
  Kind kind_ = Kind::image;
  int frames_ = 1;
  int written_ = 0;
  std::optional<image::PixelFormat> format_;
  std::unique_ptr<Video> video_;
  nlohmann::json truths_ = nlohmann::json::array();
  std::vector<std::string> files_;
  bool closed_ = false;
};

}  // namespace divcam::synth
