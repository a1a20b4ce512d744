#include "publisher.hpp"

#include <spdlog/spdlog.h>
#include <sys/types.h>

#include <chrono>
#include <opencv2/imgcodecs.hpp>

#include "divcam/image/convert.hpp"

namespace divcam::daemon {

Publisher::Publisher(const PublishConfig& config, image::PixelFormat format) : config_(config), format_(format) {}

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

void Publisher::offer_snapshot(const shm::SlotWriter& slot) {
  std::lock_guard lock(snapshot_mutex_);
  if (!snapshot_wanted_) return;
  const image::FrameView view{format_, producer_->width(), producer_->height(), slot.stride,
                              {slot.pixels, slot.capacity}};
  cv::Mat bgr;
  image::to_bgr(view, bgr);
  cv::imencode(".jpg", bgr, snapshot_jpeg_);
  snapshot_wanted_ = false;
  snapshot_ready_.notify_all();
}

std::vector<std::uint8_t> Publisher::snapshot() {
  std::unique_lock lock(snapshot_mutex_);
  snapshot_wanted_ = true;
  snapshot_ready_.wait_for(lock, std::chrono::seconds(2), [&] { return !snapshot_wanted_; });
  return snapshot_wanted_ ? std::vector<std::uint8_t>{} : snapshot_jpeg_;
}

}  // namespace divcam::daemon
