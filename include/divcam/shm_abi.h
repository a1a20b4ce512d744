/* divcam shared-memory ABI: the layout of one camera's POSIX shared-memory segment.
 *
 * Plain C (C99 and C++), fixed-width, little-endian, no padding the compiler could add
 * differently: every offset and size below is checked by a static assertion and
 * documented field by field in docs/shm-protocol.md, which also gives the reading
 * protocol (seqlock, sequence gaps, epoch, futex wake-ups).
 *
 * Segment:  [ header: 4096 bytes ] [ slot 0 ] [ slot 1 ] ... [ slot N-1 ]
 * Slot:     [ divcam_shm_slot: 256 bytes ] [ pixels: pixel_capacity bytes ] (padding to
 *           slot_size, a multiple of 4096)
 * Frame sequence s (1, 2, 3, ...) lives in slot (s - 1) % N.
 */
#ifndef DIVCAM_SHM_ABI_H
#define DIVCAM_SHM_ABI_H

#include <stddef.h>
#include <stdint.h>

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "the divcam shared-memory ABI is little-endian"
#endif

#if defined(__cplusplus)
#define DIVCAM_SHM_STATIC_ASSERT(cond, name) static_assert(cond, #name)
#elif defined(__STDC_VERSION__) && __STDC_VERSION__ >= 201112L
#define DIVCAM_SHM_STATIC_ASSERT(cond, name) _Static_assert(cond, #name)
#else /* C99: an array of negative size does not compile */
#define DIVCAM_SHM_STATIC_ASSERT(cond, name) typedef char divcam_shm_assert_##name[(cond) ? 1 : -1]
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* "DIVCSHM1" as bytes in memory order. */
#define DIVCAM_SHM_MAGIC UINT64_C(0x314D485343564944)
#define DIVCAM_SHM_ABI_VERSION 2u
#define DIVCAM_SHM_HEADER_SIZE 4096u
#define DIVCAM_SHM_SLOT_HEADER_SIZE 256u
#define DIVCAM_SHM_SLOT_ALIGN 4096u

/* divcam_shm_header.state */
#define DIVCAM_SHM_STATE_INIT 0u     /* being created: not to be read yet */
#define DIVCAM_SHM_STATE_LIVE 1u     /* a producer owns it and publishes */
#define DIVCAM_SHM_STATE_CLOSED 2u   /* the producer exited cleanly; a new one will replace it */
#define DIVCAM_SHM_STATE_REPLACED 3u /* a new segment with the same name exists: re-attach */

/* divcam_shm_measurement.flags */
#define DIVCAM_SHM_MEAS_DISTANCE_VALID (1u << 0) /* distance_m and sigma_m hold a measurement */
#define DIVCAM_SHM_MEAS_RAILS_DISABLED (1u << 1) /* the rails stage is switched off */
#define DIVCAM_SHM_MEAS_FROM_EARLIER_FRAME (1u << 2) /* measured on an earlier frame */
#define DIVCAM_SHM_MEAS_BOARD_IN_VIEW (1u << 3) /* not measured: the calibration board is in view */

#define DIVCAM_SHM_RAIL_COUNT 4

/* The rail measurement of one frame (README: distance of two parallel tracks from the four
 * rail circles' homogeneous centers in the distorted image). */
typedef struct divcam_shm_measurement {
  double distance_m;  /* track distance, metres */
  double sigma_m;     /* its standard deviation, metres */
  uint32_t flags;     /* DIVCAM_SHM_MEAS_* */
  uint32_t rails_valid; /* how many of rails[] hold a circle center (0..4), from index 0 */
  double rails[DIVCAM_SHM_RAIL_COUNT][3]; /* homogeneous circle centers (x, y, w), normalised
                                             coordinates (Eq. 1); w = 0 for a straight line */
} divcam_shm_measurement;

/* Where the frame's pixels are in the lens's coordinates (docs/shm-protocol.md, "Using the
 * frames metrically"). Output pixel (u, v), pixel centers at whole numbers, shows the
 * undistorted point of Eq. 1's normalised coordinates
 *   xi = ((u - principal_x) / pixels_per_unit, (v - principal_y) / pixels_per_unit),
 * whose ray in the camera frame is (xi, focal_c) when focal_c > 0. The rails' circle centers
 * (divcam_shm_measurement) are in the same coordinates of the distorted source image of
 * source_width x source_height pixels, its distortion center source_center_x/y pixels off
 * the image center. */
typedef struct divcam_shm_geometry {
  double scale;            /* the output policy's scale (1: one output pixel is one source pixel
                              at the distortion center) */
  double pixels_per_unit;  /* output pixels per normalised unit: half the source diagonal / scale */
  double principal_x;      /* the output pixel showing the distortion center (xi = 0) */
  double principal_y;
  double focal_c;          /* the adjusted focal length c (Sec. 3.2) in normalised units; 0: unknown */
  double source_center_x;  /* distortion center minus source image center, source pixels */
  double source_center_y;
  uint32_t source_width;   /* the distorted image the normalisation of Eq. 1 is of */
  uint32_t source_height;
} divcam_shm_geometry;

/* Everything a slot says about its frame, copied out under the slot's seqlock. */
typedef struct divcam_shm_frame {
  uint64_t sequence;        /* frame sequence of this epoch, 1, 2, ...; 0 = never written */
  int64_t capture_ns;       /* capture time, CLOCK_MONOTONIC ns (from the source) */
  int64_t publish_ns;       /* commit time, CLOCK_MONOTONIC ns */
  uint64_t source_sequence; /* the source's frame counter */
  uint32_t fourcc;          /* pixel format, V4L2 fourcc ("BGR3", "GREY", ...) */
  uint32_t width;
  uint32_t height;
  uint32_t stride;          /* bytes per row of plane 0 */
  uint64_t pixel_bytes;     /* bytes of pixels in this slot (<= header pixel_capacity) */
  double alpha;             /* the division model's alpha the frame was undistorted with (Eq. 3) */
  divcam_shm_measurement measurement;
  divcam_shm_geometry geometry; /* all zero when the producer knows no lens geometry */
} divcam_shm_frame;

typedef struct divcam_shm_slot {
  uint64_t seqlock; /* even: stable; odd: being written. Changes by 1 at begin and at commit */
  divcam_shm_frame frame;
  /* pixels follow at offset DIVCAM_SHM_SLOT_HEADER_SIZE */
} divcam_shm_slot;

typedef struct divcam_shm_header {
  /* Written once before state becomes LIVE, then constant. */
  uint64_t magic;            /* DIVCAM_SHM_MAGIC, written last during creation */
  uint32_t abi_version;      /* DIVCAM_SHM_ABI_VERSION */
  uint32_t header_size;      /* DIVCAM_SHM_HEADER_SIZE */
  uint32_t slot_header_size; /* DIVCAM_SHM_SLOT_HEADER_SIZE: pixels start this far into a slot */
  uint32_t slot_count;       /* N >= 1 */
  uint64_t slot_size;        /* bytes from one slot to the next, a multiple of 4096 */
  uint64_t slots_offset;     /* offset of slot 0 from the segment start */
  uint64_t segment_size;     /* slots_offset + N * slot_size = the object's size */
  uint64_t pixel_capacity;   /* bytes of pixel space per slot */
  uint32_t fourcc;           /* the epoch's pixel format (V4L2 fourcc) */
  uint32_t width;
  uint32_t height;
  uint32_t stride;           /* bytes per row of plane 0 */
  uint64_t epoch;            /* unique per producer instance and format; changes on restart */
  int32_t producer_pid;      /* the producer's pid (in its pid namespace) */
  uint32_t state;            /* DIVCAM_SHM_STATE_* */
  int64_t created_realtime_ns; /* CLOCK_REALTIME at creation, for humans */
  uint8_t reserved0[32];     /* zero */

  /* Written by the producer on every commit; its own cache line. */
  uint32_t wake_futex;       /* +1 after every commit and state change; FUTEX_WAKE on it */
  uint32_t reserved1;
  uint64_t head_sequence;    /* sequence of the newest committed frame; 0 = none yet */
  int64_t heartbeat_ns;      /* CLOCK_MONOTONIC ns of the producer's last sign of life */
  uint8_t reserved2[3944];   /* zero, up to DIVCAM_SHM_HEADER_SIZE */
} divcam_shm_header;

DIVCAM_SHM_STATIC_ASSERT(sizeof(double) == 8, double_is_binary64);
DIVCAM_SHM_STATIC_ASSERT(sizeof(divcam_shm_measurement) == 120, measurement_size);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_measurement, flags) == 16, meas_flags);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_measurement, rails) == 24, meas_rails);
DIVCAM_SHM_STATIC_ASSERT(sizeof(divcam_shm_geometry) == 64, geometry_size);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_geometry, source_width) == 56, geometry_source);
DIVCAM_SHM_STATIC_ASSERT(sizeof(divcam_shm_frame) == 248, frame_size);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_frame, capture_ns) == 8, frame_capture);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_frame, source_sequence) == 24, frame_source_seq);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_frame, fourcc) == 32, frame_fourcc);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_frame, pixel_bytes) == 48, frame_pixel_bytes);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_frame, alpha) == 56, frame_alpha);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_frame, measurement) == 64, frame_measurement);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_frame, geometry) == 184, frame_geometry);
DIVCAM_SHM_STATIC_ASSERT(sizeof(divcam_shm_slot) == DIVCAM_SHM_SLOT_HEADER_SIZE, slot_size);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_slot, frame) == 8, slot_frame);
DIVCAM_SHM_STATIC_ASSERT(sizeof(divcam_shm_header) == DIVCAM_SHM_HEADER_SIZE, header_size);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_header, slot_size) == 24, hdr_slot_size);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_header, pixel_capacity) == 48, hdr_capacity);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_header, fourcc) == 56, hdr_fourcc);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_header, epoch) == 72, hdr_epoch);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_header, producer_pid) == 80, hdr_pid);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_header, state) == 84, hdr_state);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_header, created_realtime_ns) == 88, hdr_created);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_header, wake_futex) == 128, hdr_futex);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_header, head_sequence) == 136, hdr_head);
DIVCAM_SHM_STATIC_ASSERT(offsetof(divcam_shm_header, heartbeat_ns) == 144, hdr_heartbeat);

#ifdef __cplusplus
}
#endif

#endif /* DIVCAM_SHM_ABI_H */
