/* The C consumer of a camera's shared-memory segment (docs/shm-protocol.md): the same
 * reader as divcam::shm::Consumer, for C programs, in the shared library libdivcam-shm
 * (installed by `cmake --install`):
 *   cc app.c $(pkg-config --cflags --libs divcam-shm)
 * or in CMake: find_package(divcam-shm 2 REQUIRED) and
 *   target_link_libraries(app PRIVATE divcam::shm)
 * Inside this source tree, link the target divcam-shm (or the static divcam_shm).
 *
 *   char error[256];
 *   divcam_shm_consumer* c = divcam_shm_attach("cam0", 2000000000, error, sizeof error);
 *   divcam_shm_read r;
 *   while (divcam_shm_next(c, -1, &r, buffer, sizeof buffer) == DIVCAM_SHM_OK)
 *     printf("%llu missed %llu\n", (unsigned long long)r.frame.sequence,
 *            (unsigned long long)r.missed);
 *   divcam_shm_detach(c);
 */
#ifndef DIVCAM_SHM_CONSUMER_H
#define DIVCAM_SHM_CONSUMER_H

#include <stddef.h>
#include <stdint.h>

#include "divcam/shm_abi.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct divcam_shm_consumer divcam_shm_consumer;

typedef struct divcam_shm_read {
  divcam_shm_frame frame; /* the slot's record; frame.pixel_bytes may exceed what was copied */
  uint64_t missed;        /* frames of this epoch that went by unread since the previous read */
  uint64_t epoch;
  int reattached;         /* 1 for the first frame from a segment that replaced the old one */
} divcam_shm_read;

#define DIVCAM_SHM_OK 0
#define DIVCAM_SHM_TIMEOUT 1
#define DIVCAM_SHM_ERROR (-1)

/* Attaches read-only to "NAME", waiting up to timeout_ns for it to appear. NULL on error,
 * with the reason in `error` (if not NULL). Only a segment owned by this process's
 * effective user or root, and writable by its owner only, is trusted. */
divcam_shm_consumer* divcam_shm_attach(const char* name, int64_t timeout_ns, char* error,
                                       size_t error_size);
/* The same, also trusting a segment owned by producer_uid (the user the producer runs
 * as; < 0: none). */
divcam_shm_consumer* divcam_shm_attach_with_owner(const char* name, int64_t timeout_ns,
                                                  int64_t producer_uid, char* error,
                                                  size_t error_size);
void divcam_shm_detach(divcam_shm_consumer* consumer);

/* The frame after the last one read / the newest frame, waiting up to timeout_ns (< 0: no
 * limit). Copies at most pixels_size bytes of pixels (pixels may be NULL if 0). Returns
 * DIVCAM_SHM_OK, DIVCAM_SHM_TIMEOUT or DIVCAM_SHM_ERROR (see divcam_shm_error). */
int divcam_shm_next(divcam_shm_consumer* consumer, int64_t timeout_ns, divcam_shm_read* out,
                    void* pixels, size_t pixels_size);
int divcam_shm_latest(divcam_shm_consumer* consumer, int64_t timeout_ns, divcam_shm_read* out,
                      void* pixels, size_t pixels_size);

/* The same, with the pixels in the consumer's own buffer, which grows to each frame (so
 * the first frame of a re-attached segment of larger frames is whole): *pixels points to
 * out->frame.pixel_bytes bytes, valid until the next read or divcam_shm_detach. */
int divcam_shm_next_frame(divcam_shm_consumer* consumer, int64_t timeout_ns, divcam_shm_read* out,
                          const uint8_t** pixels);
int divcam_shm_latest_frame(divcam_shm_consumer* consumer, int64_t timeout_ns,
                            divcam_shm_read* out, const uint8_t** pixels);

/* The current segment's header (read-only mapping; changes after a re-attach). */
const divcam_shm_header* divcam_shm_header_of(const divcam_shm_consumer* consumer);
/* 1 if a producer holds the segment, 0 if it exited or died, -1 on error. */
int divcam_shm_producer_alive(const divcam_shm_consumer* consumer);
/* DIVCAM_SHM_ABI_VERSION of the library itself: a program that loads it at run time
 * (Python's ctypes) checks that it lays out the structs as the program expects. */
uint32_t divcam_shm_library_abi_version(void);

/* The message of the last DIVCAM_SHM_ERROR ("" if none). */
const char* divcam_shm_error(const divcam_shm_consumer* consumer);

#ifdef __cplusplus
}
#endif

#endif /* DIVCAM_SHM_CONSUMER_H */
