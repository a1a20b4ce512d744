#include "publisher.hpp"

#include <spdlog/spdlog.h>
#include <sys/types.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "divcam/image/convert.hpp"
#include "divcam/rails/rail_meter.hpp"

namespace divcam::daemon {
namespace {

// The rails as straight lines of the undistorted frame, scaled by `scale` (the stream's
// width over the frame's), and the distance or why there is none. A line l = (a, b, c) of
// normalised coordinates xi (Eq. 3) passes the frame's pixels u = principal + xi
// pixels_per_unit (divcam_shm_geometry), and the scaled pixels u' with u = (u' + 0.5) /
// scale - 0.5 (pixel centers at whole numbers, as cv::resize places them).
void draw_rails(cv::Mat& bgr, double scale, const divcam_shm_geometry& geometry, const RailReading& rails) {
  const bool ok = rails.summary.ok;
  const cv::Scalar colour = ok ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255);
  const int thickness = std::max(1, static_cast<int>(std::lround(bgr.cols / 400.0)));
  for (std::size_t i = 0; i < rails.shm.rails_valid; ++i) {
    const model::Vec3& l = rails.lines[i];
    const double a = l.x(), b = l.y();
    const double c = l.z() * geometry.pixels_per_unit - a * geometry.principal_x - b * geometry.principal_y;
    const double c_scaled = scale * c + 0.5 * (a + b) * (1.0 - scale);
    const double norm2 = a * a + b * b;
    if (!(norm2 > 0.0)) continue;
    const cv::Point2d foot(-c_scaled * a / norm2, -c_scaled * b / norm2), along(-b, a);
    const double reach = 4.0 * (bgr.cols + bgr.rows);
    cv::Point p = foot + reach * along / std::sqrt(norm2), q = foot - reach * along / std::sqrt(norm2);
    if (cv::clipLine(bgr.size(), p, q)) cv::line(bgr, p, q, colour, thickness, cv::LINE_AA);
  }
  char text[96];
  if (ok) {
    std::snprintf(text, sizeof text, "d = %.3f +- %.3f m", rails.summary.distance_m, rails.summary.sigma_m);
  } else {
    const std::string why = rails::flag_text(rails.summary.flags);
    std::snprintf(text, sizeof text, "no distance: %s", why.empty() ? "-" : why.c_str());
  }
  const double font = std::max(0.4, bgr.cols / 1200.0);
  cv::putText(bgr, text, {8, static_cast<int>(24 * font / 0.5)}, cv::FONT_HERSHEY_SIMPLEX, font, colour, thickness,
              cv::LINE_AA);
}

}  // namespace

Publisher::Publisher(const PublishConfig& config, image::PixelFormat format, int stream_width, bool stream_overlay)
    : config_(config), format_(format), stream_overlay_(stream_overlay) {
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

void Publisher::offer_frame(const shm::SlotWriter& slot, const divcam_shm_geometry& geometry,
                            const RailReading* rails) {
  std::lock_guard lock(jpeg_mutex_);
  if (!snapshot_.wanted && !stream_.wanted) return;
  const image::FrameView view{format_, producer_->width(), producer_->height(), slot.stride,
                              {slot.pixels, slot.capacity}};
  cv::Mat bgr;
  image::to_bgr(view, bgr);
  for (JpegWanted* request : {&snapshot_, &stream_}) {
    if (!request->wanted) continue;
    cv::Mat shown = bgr;
    if (request->width > 0 && request->width < bgr.cols) {
      const int height = std::max(1, static_cast<int>(std::lround(double(bgr.rows) * request->width / bgr.cols)));
      cv::resize(bgr, shown, {request->width, height}, 0, 0, cv::INTER_AREA);
    }
    if (request == &stream_ && stream_overlay_ && rails) {
      if (shown.data == bgr.data) shown = bgr.clone();  // the snapshot shows the frame as it is
      draw_rails(shown, static_cast<double>(shown.cols) / bgr.cols, geometry, *rails);
    }
    cv::imencode(".jpg", shown, request->jpeg);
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
