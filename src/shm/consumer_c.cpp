// The C API over divcam::shm::Consumer: exceptions become return codes and messages.
#include "divcam/shm/consumer.h"

#include <chrono>
#include <cstdio>
#include <exception>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>

#include "divcam/shm/consumer.hpp"

struct divcam_shm_consumer {
  divcam::shm::Consumer consumer;
  std::string error;
  divcam::shm::ReceivedFrame received;  // the pixels of divcam_shm_*_frame
};

namespace {

using std::chrono::nanoseconds;

void copy_record(const divcam::shm::FrameRecord& record, divcam_shm_read* out) {
  out->frame = record.frame;
  out->missed = record.missed;
  out->epoch = record.epoch;
  out->reattached = record.reattached ? 1 : 0;
}

// Runs one read: DIVCAM_SHM_OK when `read_frame` returned true, DIVCAM_SHM_TIMEOUT when
// false, DIVCAM_SHM_ERROR with the message kept when it threw.
template <class Read>
int guarded(divcam_shm_consumer* c, Read read_frame) {
  try {
    return read_frame() ? DIVCAM_SHM_OK : DIVCAM_SHM_TIMEOUT;
  } catch (const std::exception& e) {
    c->error = e.what();
    return DIVCAM_SHM_ERROR;
  }
}

int read(divcam_shm_consumer* c, divcam::shm::ReadMode mode, std::int64_t timeout_ns,
         divcam_shm_read* out, void* pixels, std::size_t pixels_size) {
  if (c == nullptr || out == nullptr) return DIVCAM_SHM_ERROR;
  if (pixels == nullptr && pixels_size != 0) {
    c->error = "pixels is NULL but pixels_size is " + std::to_string(pixels_size);
    return DIVCAM_SHM_ERROR;
  }
  return guarded(c, [&] {
    divcam::shm::FrameRecord record;
    const std::span<std::uint8_t> destination(static_cast<std::uint8_t*>(pixels), pixels_size);
    if (!c->consumer.read(mode, nanoseconds(timeout_ns), record, destination)) return false;
    copy_record(record, out);
    return true;
  });
}

int read_frame(divcam_shm_consumer* c, divcam::shm::ReadMode mode, std::int64_t timeout_ns,
               divcam_shm_read* out, const std::uint8_t** pixels) {
  if (c == nullptr || out == nullptr || pixels == nullptr) return DIVCAM_SHM_ERROR;
  return guarded(c, [&] {
    const nanoseconds timeout(timeout_ns);
    divcam::shm::ReceivedFrame& f = c->received;
    if (!(mode == divcam::shm::ReadMode::Next ? c->consumer.next(f, timeout)
                                              : c->consumer.latest(f, timeout)))
      return false;
    copy_record(f, out);
    *pixels = f.pixels.data();
    return true;
  });
}

}  // namespace

extern "C" {

divcam_shm_consumer* divcam_shm_attach(const char* name, std::int64_t timeout_ns, char* error,
                                       std::size_t error_size) {
  return divcam_shm_attach_with_owner(name, timeout_ns, -1, error, error_size);
}

divcam_shm_consumer* divcam_shm_attach_with_owner(const char* name, std::int64_t timeout_ns,
                                                  std::int64_t producer_uid, char* error,
                                                  std::size_t error_size) {
  try {
    if (name == nullptr) throw std::invalid_argument("the shared-memory name is NULL");
    if (producer_uid > std::numeric_limits<uid_t>::max())
      throw std::invalid_argument("producer uid " + std::to_string(producer_uid) + " is out of range");
    divcam::shm::ConsumerOptions options;
    if (producer_uid >= 0) options.producer_uid = static_cast<uid_t>(producer_uid);
    return new divcam_shm_consumer{
        divcam::shm::Consumer::attach(name, nanoseconds(timeout_ns), options), {}, {}};
  } catch (const std::exception& e) {
    if (error != nullptr && error_size > 0) std::snprintf(error, error_size, "%s", e.what());
    return nullptr;
  }
}

void divcam_shm_detach(divcam_shm_consumer* consumer) { delete consumer; }

int divcam_shm_next(divcam_shm_consumer* consumer, std::int64_t timeout_ns, divcam_shm_read* out,
                    void* pixels, std::size_t pixels_size) {
  return read(consumer, divcam::shm::ReadMode::Next, timeout_ns, out, pixels, pixels_size);
}

int divcam_shm_latest(divcam_shm_consumer* consumer, std::int64_t timeout_ns,
                      divcam_shm_read* out, void* pixels, std::size_t pixels_size) {
  return read(consumer, divcam::shm::ReadMode::Latest, timeout_ns, out, pixels, pixels_size);
}

int divcam_shm_next_frame(divcam_shm_consumer* consumer, std::int64_t timeout_ns,
                          divcam_shm_read* out, const std::uint8_t** pixels) {
  return read_frame(consumer, divcam::shm::ReadMode::Next, timeout_ns, out, pixels);
}

int divcam_shm_latest_frame(divcam_shm_consumer* consumer, std::int64_t timeout_ns,
                            divcam_shm_read* out, const std::uint8_t** pixels) {
  return read_frame(consumer, divcam::shm::ReadMode::Latest, timeout_ns, out, pixels);
}

const divcam_shm_header* divcam_shm_header_of(const divcam_shm_consumer* consumer) {
  return consumer ? &consumer->consumer.header() : nullptr;
}

int divcam_shm_producer_alive(const divcam_shm_consumer* consumer) {
  if (consumer == nullptr) return -1;
  try {
    return consumer->consumer.producer_alive() ? 1 : 0;
  } catch (const std::exception&) {
    return -1;
  }
}

std::uint32_t divcam_shm_library_abi_version(void) { return DIVCAM_SHM_ABI_VERSION; }

const char* divcam_shm_error(const divcam_shm_consumer* consumer) {
  return consumer ? consumer->error.c_str() : "";
}

}  // extern "C"
