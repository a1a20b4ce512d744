#include "divcam/capture/libcamera_source.hpp"

#include <libcamera/camera.h>
#include <libcamera/camera_manager.h>
#include <libcamera/control_ids.h>
#include <libcamera/framebuffer.h>
#include <libcamera/framebuffer_allocator.h>
#include <libcamera/request.h>
#include <libcamera/stream.h>
#include <spdlog/spdlog.h>
#include <sys/mman.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cerrno>
#include <charconv>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>

#include "libcamera/libcamera_manager.hpp"
#include "v4l2/v4l2_mjpeg.hpp"
#include "divcam/capture/live_uri.hpp"
#include "divcam/core/error.hpp"
#include "divcam/image/pixel_format.hpp"

namespace divcam::capture {
namespace {

std::string camera_ids(const std::vector<std::shared_ptr<libcamera::Camera>>& cameras) {
  std::string ids;
  for (std::size_t i = 0; i < cameras.size(); ++i)
    ids += (ids.empty() ? "" : ", ") + std::to_string(i) + ": " + cameras[i]->id();
  return ids;
}

std::shared_ptr<libcamera::Camera> find_camera(libcamera::CameraManager& manager, const std::string& wanted) {
  const auto cameras = manager.cameras();
  if (cameras.empty())
    throw Error("no libcamera camera found (libcamera " + libcamera::CameraManager::version() +
                " sees no camera on this machine); cannot open libcamera:" + wanted);
  std::size_t index = 0;
  const auto [end, error] = std::from_chars(wanted.data(), wanted.data() + wanted.size(), index);
  if (error == std::errc{} && end == wanted.data() + wanted.size()) {
    if (index >= cameras.size())
      throw Error("libcamera camera index " + wanted + " is out of range; the cameras are " + camera_ids(cameras));
    return cameras[index];
  }
  if (auto camera = manager.get(wanted)) return camera;
  throw Error("no libcamera camera with id '" + wanted + "'; the cameras are " + camera_ids(cameras));
}

// A control value of the control's own type, checked against the camera's range.
libcamera::ControlValue control_value(const libcamera::ControlId& id, const libcamera::ControlInfo& info,
                                      double value) {
  const std::string what = "libcamera control " + id.name() + " = " + std::to_string(value);
  const auto check = [&](auto typed) {
    using T = decltype(typed);
    const auto lo = info.min().get<T>(), hi = info.max().get<T>();
    if (typed < lo || typed > hi)
      throw Error(what + " is outside the camera's range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return libcamera::ControlValue(typed);
  };
  if (info.min().isArray()) throw Error(what + ": array controls cannot be set from the config");
  switch (id.type()) {
    case libcamera::ControlTypeBool: return libcamera::ControlValue(value != 0.0);
    case libcamera::ControlTypeInteger32: return check(static_cast<std::int32_t>(value));
    case libcamera::ControlTypeInteger64: return check(static_cast<std::int64_t>(value));
    case libcamera::ControlTypeFloat: return check(static_cast<float>(value));
    default: throw Error(what + ": controls of this type cannot be set from the config");
  }
}

}  // namespace

class LibcameraSource::Impl {
 public:
  explicit Impl(LibcameraOptions options) : options_(std::move(options)), manager_(shared_camera_manager()) {
    camera_ = find_camera(*manager_, options_.camera);
    if (camera_->acquire() != 0) throw Error("libcamera camera " + camera_->id() + " is in use by another process");
    acquired_ = true;
    try {
      configure();
      allocate();
      start();
    } catch (...) {
      stop();
      throw;
    }
  }
  ~Impl() { stop(); }

  SourceInfo info() const { return info_; }
  SourceStats stats() const { return stats_; }

  ReadStatus read(image::Frame& out, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      if (options_.max_frames != 0 && stats_.frames >= options_.max_frames) return ReadStatus::end_of_stream;
      libcamera::Request* request = nullptr;
      {
        std::unique_lock lock(mutex_);
        if (!done_.wait_until(lock, deadline, [&] { return !completed_.empty() || disconnected_; })) {
          ++stats_.timeouts;
          return ReadStatus::timeout;
        }
        if (completed_.empty()) throw Error("libcamera camera " + camera_->id() + " was disconnected");
        request = completed_.front();
        completed_.pop_front();
      }
      if (take(*request, out)) return ReadStatus::frame;
    }
  }

 private:
  void configure() {
    config_ = camera_->generateConfiguration({libcamera::StreamRole::VideoRecording});
    if (!config_ || config_->empty()) throw Error("libcamera camera " + camera_->id() + " offers no video stream");
    auto& stream = config_->at(0);
    if (options_.format) stream.pixelFormat = libcamera::PixelFormat(libcamera_fourcc(*options_.format));
    if (options_.width > 0) stream.size.width = static_cast<unsigned>(options_.width);
    if (options_.height > 0) stream.size.height = static_cast<unsigned>(options_.height);
    stream.bufferCount = options_.buffer_count;
    const auto asked = stream.toString();
    if (config_->validate() == libcamera::CameraConfiguration::Invalid)
      throw Error("libcamera camera " + camera_->id() + " cannot stream " + asked);
    if (stream.toString() != asked) spdlog::info("libcamera {}: asked {}, granted {}", camera_->id(), asked, stream.toString());
    const auto format = from_libcamera_fourcc(stream.pixelFormat.fourcc());
    if (!format)
      throw Error("libcamera camera " + camera_->id() + " streams " + stream.pixelFormat.toString() +
                  ", which divcam does not handle; ask for one of " + image::format_names());
    if (camera_->configure(config_.get()) != 0)
      throw Error("libcamera camera " + camera_->id() + " rejected the configuration " + stream.toString());
    format_ = *format;
    stride_ = stream.stride;
    const bool decoded = format_ == image::PixelFormat::MJPEG && options_.decode_mjpeg;
    info_.uri = "libcamera:" + options_.camera;
    info_.backend = "libcamera";
    info_.format = decoded ? image::PixelFormat::BGR24 : format_;
    info_.width = static_cast<int>(stream.size.width);
    info_.height = static_cast<int>(stream.size.height);
    info_.metadata = {{"libcamera.id", camera_->id()}, {"libcamera.stream", stream.toString()}};
  }

  void allocate() {
    stream_ = config_->at(0).stream();
    allocator_ = std::make_unique<libcamera::FrameBufferAllocator>(camera_);
    if (allocator_->allocate(stream_) < 0) throw Error("libcamera could not allocate buffers for " + camera_->id());
    for (const auto& buffer : allocator_->buffers(stream_)) {
      auto request = camera_->createRequest(requests_.size());
      if (!request || request->addBuffer(stream_, buffer.get()) != 0)
        throw Error("libcamera could not create a request for " + camera_->id());
      map(*buffer);
      requests_.push_back(std::move(request));
    }
  }

  // Maps each dmabuf once; planes are views into the mappings.
  void map(const libcamera::FrameBuffer& buffer) {
    std::vector<std::span<const std::uint8_t>> planes;
    for (const auto& plane : buffer.planes()) {
      const int fd = plane.fd.get();
      auto mapping = mappings_.find(fd);
      if (mapping == mappings_.end()) {
        std::size_t length = 0;
        for (const auto& p : buffer.planes())
          if (p.fd.get() == fd) length = std::max<std::size_t>(length, p.offset + p.length);
        void* address = ::mmap(nullptr, length, PROT_READ, MAP_SHARED, fd, 0);
        if (address == MAP_FAILED) throw Error(std::string("libcamera buffer mmap failed: ") + std::strerror(errno));
        mapping = mappings_.emplace(fd, std::span<const std::uint8_t>(static_cast<const std::uint8_t*>(address), length)).first;
      }
      planes.push_back(mapping->second.subspan(plane.offset, plane.length));
    }
    planes_[&buffer] = std::move(planes);
  }

  void start() {
    libcamera::ControlList controls(camera_->controls());
    for (const auto& [name, value] : options_.controls) {
      const auto& available = camera_->controls();
      const auto found = std::find_if(available.begin(), available.end(),
                                      [&name = name](const auto& entry) { return entry.first->name() == name; });
      if (found == available.end()) {
        std::string names;
        for (const auto& entry : available) names += (names.empty() ? "" : ", ") + entry.first->name();
        throw Error("unknown libcamera control '" + name + "' for camera " + camera_->id() + "; it has: " + names);
      }
      controls.set(found->first->id(), control_value(*found->first, found->second, value));
    }
    if (options_.fps > 0.0) {
      if (available_has(libcamera::controls::FrameDurationLimits)) {
        const auto duration = static_cast<std::int64_t>(std::llround(1e6 / options_.fps));
        const std::array<std::int64_t, 2> limits{duration, duration};
        controls.set(libcamera::controls::FrameDurationLimits, libcamera::Span<const std::int64_t, 2>(limits));
        info_.fps = options_.fps;
      } else {
        spdlog::warn("libcamera {}: the camera cannot set its frame rate; asked {} fps", camera_->id(), options_.fps);
      }
    }
    camera_->requestCompleted.connect(this, &Impl::on_request_completed);
    camera_->disconnected.connect(this, &Impl::on_disconnected);
    if (camera_->start(&controls) != 0) throw Error("libcamera camera " + camera_->id() + " did not start");
    started_ = true;
    for (auto& request : requests_)
      if (camera_->queueRequest(request.get()) != 0) throw Error("libcamera refused a request for " + camera_->id());
  }

  bool available_has(const libcamera::ControlId& id) const {
    return camera_->controls().find(&id) != camera_->controls().end();
  }

  // Copies a completed request's frame out and sends the request back, on every path.
  bool take(libcamera::Request& request, image::Frame& out) {
    struct Requeue {
      Impl& self;
      libcamera::Request& request;
      ~Requeue() {
        if (!self.started_) return;
        request.reuse(libcamera::Request::ReuseBuffers);
        self.camera_->queueRequest(&request);
      }
    } requeue{*this, request};
    const libcamera::FrameBuffer* buffer = request.findBuffer(stream_);
    if (request.status() == libcamera::Request::RequestCancelled || !buffer) return false;
    const auto& metadata = buffer->metadata();
    if (last_sequence_ && metadata.sequence > *last_sequence_ + 1) stats_.sequence_gaps += metadata.sequence - *last_sequence_ - 1;
    last_sequence_ = metadata.sequence;
    if (metadata.status != libcamera::FrameMetadata::FrameSuccess || !copy(*buffer, out)) {
      ++stats_.corrupt;
      return false;
    }
    out.info.timestamp_ns = request.metadata().get(libcamera::controls::SensorTimestamp)
                                .value_or(static_cast<std::int64_t>(metadata.timestamp));
    out.info.sequence = metadata.sequence;
    ++stats_.frames;
    return true;
  }

  bool copy(const libcamera::FrameBuffer& buffer, image::Frame& out) {
    const auto& planes = planes_.at(&buffer);
    const auto used = buffer.metadata().planes();
    if (format_ == image::PixelFormat::MJPEG) {
      const auto jpeg = planes[0].first(std::min<std::size_t>(used[0].bytesused, planes[0].size()));
      const auto problem = options_.decode_mjpeg ? decode_mjpeg_frame(jpeg, info_.width, info_.height, decoded_, out)
                                                 : mjpeg_marker_problem(jpeg);
      if (problem) spdlog::debug("libcamera {}: dropped a corrupt frame: {}", camera_->id(), *problem);
      if (!problem && !options_.decode_mjpeg) out.assign(format_, info_.width, info_.height, 0, jpeg);
      return !problem;
    }
    // Planes back to back as image::Frame lays them out (one copy when they already are).
    const auto need = image::frame_bytes(format_, info_.width, info_.height, stride_);
    const bool contiguous = std::all_of(planes.begin() + 1, planes.end(), [&](const auto& p) {
      return p.data() == (&p)[-1].data() + (&p)[-1].size();
    });
    if (contiguous && planes[0].data() + need <= planes.back().data() + planes.back().size()) {
      out.assign(format_, info_.width, info_.height, stride_, {planes[0].data(), need});
      return true;
    }
    scratch_.clear();
    for (const auto& p : planes) scratch_.insert(scratch_.end(), p.begin(), p.end());
    if (scratch_.size() < need) return false;
    out.assign(format_, info_.width, info_.height, stride_, {scratch_.data(), need});
    return true;
  }

  void on_request_completed(libcamera::Request* request) {
    {
      const std::lock_guard lock(mutex_);
      completed_.push_back(request);
    }
    done_.notify_one();
  }

  void on_disconnected() {
    {
      const std::lock_guard lock(mutex_);
      disconnected_ = true;
    }
    done_.notify_one();
  }

  void stop() {
    if (started_) {
      started_ = false;
      camera_->stop();  // completes (cancels) every queued request
    }
    if (camera_) {
      camera_->requestCompleted.disconnect(this);
      camera_->disconnected.disconnect(this);
    }
    completed_.clear();
    requests_.clear();
    for (const auto& [fd, mapping] : mappings_) ::munmap(const_cast<std::uint8_t*>(mapping.data()), mapping.size());
    mappings_.clear();
    planes_.clear();
    if (allocator_ && stream_) allocator_->free(stream_);
    allocator_.reset();
    if (acquired_) camera_->release();
    acquired_ = false;
    camera_.reset();
  }

  LibcameraOptions options_;
  std::shared_ptr<libcamera::CameraManager> manager_;
  std::shared_ptr<libcamera::Camera> camera_;
  std::unique_ptr<libcamera::CameraConfiguration> config_;
  libcamera::Stream* stream_ = nullptr;
  std::unique_ptr<libcamera::FrameBufferAllocator> allocator_;
  std::vector<std::unique_ptr<libcamera::Request>> requests_;
  std::map<int, std::span<const std::uint8_t>> mappings_;
  std::map<const libcamera::FrameBuffer*, std::vector<std::span<const std::uint8_t>>> planes_;
  bool acquired_ = false, started_ = false;
  image::PixelFormat format_ = image::PixelFormat::GREY;
  std::size_t stride_ = 0;
  SourceInfo info_;
  SourceStats stats_;
  std::optional<unsigned> last_sequence_;
  cv::Mat decoded_;
  std::vector<std::uint8_t> scratch_;

  std::mutex mutex_;  // completed_ and disconnected_ are written on libcamera's thread
  std::condition_variable done_;
  std::deque<libcamera::Request*> completed_;
  bool disconnected_ = false;
};

LibcameraSource::LibcameraSource(LibcameraOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
LibcameraSource::~LibcameraSource() = default;
SourceInfo LibcameraSource::info() const { return impl_->info(); }
SourceStats LibcameraSource::stats() const { return impl_->stats(); }
ReadStatus LibcameraSource::read(image::Frame& out, std::chrono::milliseconds timeout) {
  return impl_->read(out, timeout);
}

LibcameraOptions parse_libcamera_uri(const std::string& uri) {
  const LiveUri parts = parse_live_uri(uri, "libcamera:");
  LibcameraOptions options;
  options.camera = parts.target.empty() ? "0" : parts.target;
  apply_stream_keys(parts, options);
  for (const auto& [name, value] : parts.controls) options.controls[name] = value;
  return options;
}

std::unique_ptr<FrameSource> open_libcamera_source(const std::string& uri, const SourceOptions& options) {
  auto libcamera = parse_libcamera_uri(uri);
  libcamera.max_frames = options.max_frames;
  return std::make_unique<LibcameraSource>(std::move(libcamera));
}

}  // namespace divcam::capture
