#include "publisher.hpp"

#include <spdlog/spdlog.h>
#include <sys/types.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "divcam/image/convert.hpp"

namespace divcam::daemon {

Publisher::Publisher(const PublishConfig& config, image::PixelFormat format, int stream_width)
    : config_(config), format_(format) {
  stream_.width = stream_width;
}

void Publisher::open(int width, int height) {
  producer_.reset();  // marks the segment closed and frees the name for create()
  shm::ProducerConfig pc;
  pc.slots = static_cast<std::uint32_t>(config_.slots);
  pc.width = width;
  pc.height = height;
  pc.format = format_;
  pc.mode = static_cast<mode_t>(config_.mode);
  pc.group = config_.group;
  producer_.emplace(shm::Producer::create(config_.shm_name, pc));
  spdlog::info("publishing {} {}x{} frames to /dev/shm/{} ({} slots)", image::name(format_), width, height,
               config_.shm_name, pc.slots);
}

void Publisher::open_for(int width, int height) {
  if (!producer_ || producer_->width() != width || producer_->height() != height) open(width, height);
}

void Publisher::heartbeat() {
  if (producer_) producer_->heartbeat();
}

void Publisher::offer_frame(const shm::SlotWriter& slot) {
  std::lock_guard lock(jpeg_mutex_);
  if (!snapshot_.wanted && !stream_.wanted) return;
  const image::FrameView view{format_, producer_->width(), producer_->height(), slot.stride,
                              {slot.pixels, slot.capacity}};
  cv::Mat bgr;
  image::to_bgr(view, bgr);
  for (JpegWanted* request : {&snapshot_, &stream_}) {
    if (!request->wanted) continue;
    if (request->width > 0 && request->width < bgr.cols) {
      const int height = std::max(1, static_cast<int>(std::lround(double(bgr.rows) * request->width / bgr.cols)));
      cv::Mat smaller;
      cv::resize(bgr, smaller, {request->width, height}, 0, 0, cv::INTER_AREA);
      cv::imencode(".jpg", smaller, request->jpeg);
    } else {
      cv::imencode(".jpg", bgr, request->jpeg);
    }
    request->wanted = false;
  }
  jpeg_ready_.notify_all();
}

std::vector<std::uint8_t> Publisher::next_jpeg(JpegWanted& request) {
  std::unique_lock lock(jpeg_mutex_);
  request.wanted = true;
  jpeg_ready_.wait_for(lock, std::chrono::seconds(2), [&] { return !request.wanted; });
  return request.wanted ? std::vector<std::uint8_t>{} : request.jpeg;
}

}  // namespace divcam::daemon
