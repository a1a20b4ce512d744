// Replay of single images and image sequences (a directory or a glob pattern).
#include <glob.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "replay/replay_source.hpp"
#include "divcam/core/error.hpp"
#include "divcam/image/convert.hpp"
#include "divcam/image/decode.hpp"

namespace divcam::capture {
namespace {

class ImageReplay final : public ReplaySource {
 public:
  ImageReplay(const std::string& uri, std::vector<std::string> paths, const SourceOptions& options)
      : ReplaySource(uri, options),
        paths_(std::move(paths)) {
    set_fps(kImageSequenceFps);
    prime();
  }

 protected:
  bool next_frame(image::Frame& out) override {
    for (; index_ < paths_.size(); ++index_) {
      // A single image that cannot be read (too large, truncated, corrupt) is an error; in
      // a sequence the image is skipped, warned about and counted as corrupt.
      cv::Mat decoded;
      try {
        decoded = read_8bit(paths_[index_]);
      } catch (const Error& e) {
        if (paths_.size() == 1) throw;
        spdlog::warn("{}: {}; skipped", info().uri, e.what());
        count_corrupt();
        continue;
      }
      image::from_mat(decoded, decoded.channels() == 1 ? image::PixelFormat::GREY : image::PixelFormat::BGR24, out);
      out.info.timestamp_ns = static_cast<std::int64_t>(static_cast<double>(index_) * 1e9 / kImageSequenceFps);
      out.info.sequence = index_++;
      return true;
    }
    return false;
  }

  void rewind() override { index_ = 0; }

 private:
  // 16-bit images scaled to 8 bits by the depth of their data, rounding (OpenCV would
  // drop the low byte). PNG stores n-bit samples scaled to the full 16 bits (TUM-VI's
  // 12-bit data as multiples of 16), but machine-vision drivers often write 12-bit data
  // unscaled into the low bits, which >> 8 turns black (levels 0..15): an image with no
  // sample above 4095 is read as such data. (A full-range image that dark would be black
  // in 8 bits anyway.) Other depths are converted as OpenCV does. ANYCOLOR keeps grey
  // images grey (GREY frames) and gives BGR for the rest.
  // Throws divcam::Error when the image is refused or does not decode.
  cv::Mat read_8bit(const std::string& path) {
    cv::Mat image = image::read_image(path, cv::IMREAD_ANYCOLOR | cv::IMREAD_ANYDEPTH);
    if (image.depth() == CV_8U) return image;
    if (image.depth() != CV_16U) return image::read_image(path, cv::IMREAD_ANYCOLOR);
    double max = 0.0;
    cv::minMaxLoc(image.reshape(1), nullptr, &max);
    const bool low_12_bits = max <= 4095.0;
    if (low_12_bits && !said_12_bit_) {
      spdlog::info("{}: 16-bit with no sample above 4095, read as 12-bit data", path);
      said_12_bit_ = true;
    }
    image.convertTo(image, CV_8U, 255.0 / (low_12_bits ? 4095.0 : 65535.0));
    return image;
  }

  std::vector<std::string> paths_;
  std::size_t index_ = 0;
  bool said_12_bit_ = false;
};

bool is_image_file(const std::filesystem::path& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec) && cv::haveImageReader(path.string());
}

}  // namespace

std::vector<std::string> list_images(const std::string& pattern_or_directory) {
  std::vector<std::string> paths;
  std::error_code ec;
  if (std::filesystem::is_directory(pattern_or_directory, ec)) {
    for (const auto& entry : std::filesystem::directory_iterator(pattern_or_directory, ec))
      if (is_image_file(entry.path())) paths.push_back(entry.path().string());
    std::sort(paths.begin(), paths.end());
  } else {
    glob_t matches{};
    if (::glob(pattern_or_directory.c_str(), 0, nullptr, &matches) == 0)
      for (std::size_t i = 0; i < matches.gl_pathc; ++i)
        if (is_image_file(matches.gl_pathv[i])) paths.emplace_back(matches.gl_pathv[i]);
    ::globfree(&matches);  // glob sorts its matches by name
  }
  if (paths.empty()) throw Error("no image files match " + pattern_or_directory);
  return paths;
}

std::unique_ptr<FrameSource> open_image_replay(const std::string& uri, std::vector<std::string> paths,
                                               const SourceOptions& options) {
  return std::make_unique<ImageReplay>(uri, std::move(paths), options);
}

}  // namespace divcam::capture
