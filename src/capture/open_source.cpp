// capture::open_source: one table from URI scheme to backend. A backend is added with
// one line in kSchemes (its sources in a folder of their own, its library in CMakeLists.txt).
#include <algorithm>
#include <array>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string_view>

#include "divcam/capture/frame_source.hpp"
#include "divcam/capture/libcamera_source.hpp"
#include "replay/replay_source.hpp"
#include "divcam/capture/shm_source.hpp"
#include "v4l2/v4l2_source.hpp"
#include "divcam/core/error.hpp"
#include "divcam/record/mcap_records.hpp"
#include "synth/synth_source.hpp"

namespace divcam::capture {
namespace {

// A backend is handed the whole URI.
using Opener = std::unique_ptr<FrameSource> (*)(const std::string& uri, const SourceOptions& options);

bool starts_with_mcap_magic(const std::string& path) {
  std::array<char, record::kMcapMagic.size()> head{};
  std::ifstream file(path, std::ios::binary);
  file.read(head.data(), head.size());
  return file.gcount() == static_cast<std::streamsize>(head.size()) &&
         std::equal(head.begin(), head.end(), record::kMcapMagic.begin(),
                    [](char a, std::uint8_t b) { return static_cast<std::uint8_t>(a) == b; });
}

// Recordings, videos, images, directories and globs of images, told apart by content
// where that is cheap (the MCAP magic, OpenCV's image signatures).
std::unique_ptr<FrameSource> open_file(const std::string& path, const SourceOptions& options) {
  if (path.empty()) throw Error("the source path is empty");
  if (path.find_first_of("*?[") != std::string::npos) return open_image_replay(path, list_images(path), options);
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) throw Error("source " + path + " does not exist");
  if (std::filesystem::is_directory(status)) return open_image_replay(path, list_images(path), options);
  if (starts_with_mcap_magic(path) || std::filesystem::path(path).extension() == ".mcap")
    return open_mcap_replay(path, options);
  if (cv::haveImageReader(path)) return open_image_replay(path, {path}, options);
  return open_video_replay(path, options);
}

// The opener of a backend that takes what follows the scheme (a path, a synth spec); the
// live backends parse the whole URI, which their messages name.
template <auto open>
std::unique_ptr<FrameSource> after_scheme(const std::string& uri, const SourceOptions& options) {
  return open(std::string(split_source_uri(uri).rest), options);
}

struct Scheme {
  std::string_view prefix;
  Opener open;
};

constexpr std::array kSchemes{
    Scheme{"file:", after_scheme<open_file>},
    Scheme{"v4l2:", open_v4l2_source},
    Scheme{"libcamera:", open_libcamera_source},
    Scheme{"synth:", after_scheme<open_synth_source>},
    Scheme{"shm:", open_shm_source},
};

std::string known_schemes() {
  std::string out;
  for (const auto& scheme : kSchemes) out += std::string(out.empty() ? "" : ", ") + std::string(scheme.prefix);
  return out;
}

}  // namespace

// "name:" at the start, as in "v4l2:/dev/video0" (a path like "./a:b" has a '/' first).
SourceUri split_source_uri(std::string_view uri) {
  const auto colon = uri.find(':');
  if (colon == std::string_view::npos || colon == 0) return {{}, uri};
  const auto name = uri.substr(0, colon);
  const bool word = std::all_of(name.begin(), name.end(), [](unsigned char c) { return std::isalnum(c) || c == '_'; });
  if (!word) return {{}, uri};
  return {uri.substr(0, colon + 1), uri.substr(colon + 1)};
}

std::unique_ptr<FrameSource> open_source(const std::string& uri, const SourceOptions& options) {
  const SourceUri parts = split_source_uri(uri);
  for (const auto& scheme : kSchemes)
    if (parts.scheme == scheme.prefix) return scheme.open(uri, options);
  const auto scheme = parts.scheme;
  std::error_code ec;
  if (!scheme.empty() && !std::filesystem::exists(uri, ec))
    throw Error("unknown source scheme '" + std::string(scheme) + "' in " + uri + "; known schemes: " +
                known_schemes() + ", or a path to a recording, video, image, directory or glob of images");
  return open_file(uri, options);
}

}  // namespace divcam::capture
