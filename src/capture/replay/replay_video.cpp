// Replay of anything cv::VideoCapture opens (files of the codecs OpenCV's backends read).
#include <opencv2/videoio.hpp>

#include "replay/replay_source.hpp"
#include "divcam/core/error.hpp"
#include "divcam/image/convert.hpp"

namespace divcam::capture {
namespace {

class VideoReplay final : public ReplaySource {
 public:
  VideoReplay(const std::string& path, const SourceOptions& options)
      : ReplaySource(path, options), path_(path) {
    open();
    const double fps = capture_.get(cv::CAP_PROP_FPS);
    // Containers without a rate (or with a nonsense one) play like an image sequence.
    fps_ = fps > 0 && fps < 1000 ? fps : kImageSequenceFps;
    set_fps(fps_);
    prime();
  }

 protected:
  bool next_frame(image::Frame& out) override {
    if (!capture_.read(bgr_) || bgr_.empty()) return false;
    image::from_mat(bgr_, image::PixelFormat::BGR24, out);
    out.info.timestamp_ns = static_cast<std::int64_t>(static_cast<double>(index_) * 1e9 / fps_);
    out.info.sequence = index_++;
    return true;
  }

  void rewind() override {
    capture_.release();
    open();
  }

 private:
  void open() {
    index_ = 0;
    // FFmpeg reads video files; letting OpenCV probe every backend (GStreamer, camera
    // libraries) for a file is slow and leaks inside those libraries.
    if (!capture_.open(path_, cv::CAP_FFMPEG))
      throw Error("cannot open " + path_ + ": it is not an MCAP recording, an image OpenCV reads, "
                  "or a video cv::VideoCapture opens");
  }

  std::string path_;
  cv::VideoCapture capture_;
  cv::Mat bgr_;
  double fps_ = kImageSequenceFps;
  std::uint64_t index_ = 0;
};

}  // namespace

std::unique_ptr<FrameSource> open_video_replay(const std::string& path, const SourceOptions& options) {
  return std::make_unique<VideoReplay>(path, options);
}

}  // namespace divcam::capture
