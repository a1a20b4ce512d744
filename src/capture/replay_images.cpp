// Replay of single images and image sequences (a directory or a glob pattern).
#include <glob.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "divcam/capture/replay_source.hpp"
#include "divcam/core/error.hpp"
#include "divcam/image/convert.hpp"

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
      // ANYCOLOR keeps grey images grey (GREY frames) and gives BGR for the rest.
      const cv::Mat decoded = cv::imread(paths_[index_], cv::IMREAD_ANYCOLOR);
      if (decoded.empty()) {
        spdlog::warn("{}: cannot read the image {}; skipped", info().uri, paths_[index_]);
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
  std::vector<std::string> paths_;
  std::size_t index_ = 0;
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
