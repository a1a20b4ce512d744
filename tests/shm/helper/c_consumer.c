/* A consumer written in C99 against include/divcam/shm/consumer.h.
 * Usage: shm_c_consumer NAME FRAMES TIMEOUT_MS
 * Prints "attached", then per frame "SEQUENCE MISSED PIXEL_ERRORS RECORD_OK" (1: measurement
 * and geometry are the pattern's), and exits 0 after FRAMES frames, 2 on a timeout, 1 on
 * an error. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../pattern.h"
#include "divcam/shm/consumer.h"

int main(int argc, char** argv) {
  char error[256];
  divcam_shm_consumer* consumer;
  const divcam_shm_header* header;
  uint8_t* pixels;
  long frames, i;
  int64_t timeout_ns;
  if (argc != 4) {
    fprintf(stderr, "usage: %s NAME FRAMES TIMEOUT_MS\n", argv[0]);
    return 1;
  }
  frames = atol(argv[2]);
  timeout_ns = (int64_t)atol(argv[3]) * 1000000;
  consumer = divcam_shm_attach(argv[1], timeout_ns, error, sizeof error);
  if (consumer == NULL) {
    fprintf(stderr, "attach: %s\n", error);
    return 1;
  }
  header = divcam_shm_header_of(consumer);
  pixels = malloc(header->pixel_capacity);
  printf("attached\n");
  fflush(stdout);
  for (i = 0; i < frames; ++i) {
    divcam_shm_read r;
    divcam_shm_measurement expected;
    divcam_shm_geometry expected_geometry;
    const int status = divcam_shm_next(consumer, timeout_ns, &r, pixels, header->pixel_capacity);
    if (status == DIVCAM_SHM_TIMEOUT) {
      printf("timeout\n");
      free(pixels);
      divcam_shm_detach(consumer);
      return 2;
    }
    if (status != DIVCAM_SHM_OK) {
      fprintf(stderr, "read: %s\n", divcam_shm_error(consumer));
      free(pixels);
      divcam_shm_detach(consumer);
      return 1;
    }
    expected = pattern_measurement(r.frame.sequence);
    expected_geometry = pattern_geometry(r.frame.sequence);
    printf("%llu %llu %lu %d\n", (unsigned long long)r.frame.sequence,
           (unsigned long long)r.missed,
           (unsigned long)pattern_errors(pixels, r.frame.pixel_bytes, r.frame.sequence),
           memcmp(&expected, &r.frame.measurement, sizeof expected) == 0 &&
               memcmp(&expected_geometry, &r.frame.geometry, sizeof expected_geometry) == 0);
    fflush(stdout);
  }
  free(pixels);
  divcam_shm_detach(consumer);
  return 0;
}
