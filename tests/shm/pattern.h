/* Test frames whose every byte says which frame they belong to, shared by the C++ tests,
 * the C consumer and the producer helper (the Python test mirrors it). Pixels are 64-bit
 * words w[i] = sequence * K + i, so a copy that mixes two frames fails check_pattern at
 * every word that came from the other frame. */
#ifndef DIVCAM_TESTS_SHM_PATTERN_H
#define DIVCAM_TESTS_SHM_PATTERN_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "divcam/shm_abi.h"

#define PATTERN_K UINT64_C(0x9E3779B97F4A7C15)

static inline void fill_pattern(uint8_t* pixels, size_t bytes, uint64_t sequence) {
  size_t i;
  for (i = 0; i + 8 <= bytes; i += 8) {
    const uint64_t word = sequence * PATTERN_K + i / 8;
    memcpy(pixels + i, &word, 8);
  }
}

/* Number of words that do not belong to frame `sequence` (0: an intact frame). */
static inline size_t pattern_errors(const uint8_t* pixels, size_t bytes, uint64_t sequence) {
  size_t i, errors = 0;
  for (i = 0; i + 8 <= bytes; i += 8) {
    uint64_t word;
    memcpy(&word, pixels + i, 8);
    errors += word != sequence * PATTERN_K + i / 8;
  }
  return errors;
}

/* The measurement the helper publishes with frame `sequence`. */
static inline divcam_shm_measurement pattern_measurement(uint64_t sequence) {
  divcam_shm_measurement m;
  int r, k;
  memset(&m, 0, sizeof m);
  m.distance_m = 1.5 + (double)sequence / 1024.0; /* exact: no rounding to differ in */
  m.sigma_m = (double)(sequence % 100) / 4096.0;
  m.flags = DIVCAM_SHM_MEAS_DISTANCE_VALID;
  m.rails_valid = (uint32_t)(sequence % 5);
  for (r = 0; r < DIVCAM_SHM_RAIL_COUNT; ++r)
    for (k = 0; k < 3; ++k) m.rails[r][k] = (double)sequence + 0.25 * r + 0.0625 * k;
  return m;
}

/* The output geometry the helper publishes with frame `sequence`: every field distinct. */
static inline divcam_shm_geometry pattern_geometry(uint64_t sequence) {
  divcam_shm_geometry g;
  memset(&g, 0, sizeof g);
  g.scale = 1.0 + (double)sequence / 512.0;
  g.pixels_per_unit = 700.0 + (double)sequence;
  g.principal_x = 319.5 + (double)sequence / 8.0;
  g.principal_y = 239.5 - (double)sequence / 8.0;
  g.focal_c = 1.25 + (double)sequence / 256.0;
  g.source_center_x = (double)sequence / 4.0;
  g.source_center_y = -(double)sequence / 4.0;
  g.source_width = 640u + (uint32_t)(sequence % 7);
  g.source_height = 480u + (uint32_t)(sequence % 11);
  return g;
}

static inline double pattern_alpha(uint64_t sequence) { return -0.25 + (double)sequence / 1048576.0; }
static inline int64_t pattern_capture_ns(uint64_t sequence) { return (int64_t)(sequence * 1000); }

#endif /* DIVCAM_TESTS_SHM_PATTERN_H */
