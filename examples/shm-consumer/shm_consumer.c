/* A consumer of a divcam camera's shared-memory frames, built against the installed
 * libdivcam-shm (README.md in this folder):
 *
 *   shm_consumer NAME [FRAMES] [TIMEOUT_S]
 *
 * Prints one line per frame: its sequence, the frames missed before it, its size and
 * format, the alpha it was undistorted with, where output pixels are in the lens's
 * normalised coordinates (the geometry), and the rail measurement. Exits 0 after FRAMES
 * frames (default 10), 2 when none comes within TIMEOUT_S seconds (default 10), 1 on an
 * error. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <divcam/shm/consumer.h>

int main(int argc, char** argv) {
  if (argc < 2 || argc > 4) {
    fprintf(stderr, "usage: %s NAME [FRAMES] [TIMEOUT_S]\n", argv[0]);
    return 1;
  }
  const long frames = argc > 2 ? atol(argv[2]) : 10;
  const int64_t timeout_ns = (int64_t)((argc > 3 ? atof(argv[3]) : 10.0) * 1e9);
  char error[256];
  divcam_shm_consumer* consumer = divcam_shm_attach(argv[1], timeout_ns, error, sizeof error);
  if (consumer == NULL) {
    fprintf(stderr, "shm_consumer: %s\n", error);
    return 1;
  }
  /* One frame's pixels; a re-attached segment may hold larger frames, which are cut. */
  const size_t capacity = (size_t)divcam_shm_header_of(consumer)->pixel_capacity;
  unsigned char* pixels = malloc(capacity);
  int status = 0;
  for (long i = 0; i < frames && status == 0; ++i) {
    divcam_shm_read r;
    const int result = divcam_shm_next(consumer, timeout_ns, &r, pixels, capacity);
    if (result == DIVCAM_SHM_TIMEOUT) {
      fprintf(stderr, "shm_consumer: no frame within the timeout\n");
      status = 2;
    } else if (result != DIVCAM_SHM_OK) {
      fprintf(stderr, "shm_consumer: %s\n", divcam_shm_error(consumer));
      status = 1;
    } else {
      const divcam_shm_frame* f = &r.frame;
      const divcam_shm_geometry* g = &f->geometry;
      const char fourcc[5] = {(char)f->fourcc, (char)(f->fourcc >> 8), (char)(f->fourcc >> 16),
                              (char)(f->fourcc >> 24), 0};
      printf("sequence=%llu missed=%llu size=%ux%u stride=%u format=%s pixel_bytes=%llu "
             "alpha=%.17g scale=%.17g pixels_per_unit=%.17g principal=%.17g,%.17g "
             "focal_c=%.17g source=%ux%u distance_valid=%d distance_m=%.17g\n",
             (unsigned long long)f->sequence, (unsigned long long)r.missed, f->width, f->height,
             f->stride, fourcc, (unsigned long long)f->pixel_bytes, f->alpha, g->scale,
             g->pixels_per_unit, g->principal_x, g->principal_y, g->focal_c, g->source_width,
             g->source_height, (f->measurement.flags & DIVCAM_SHM_MEAS_DISTANCE_VALID) != 0,
             f->measurement.distance_m);
      fflush(stdout);
    }
  }
  free(pixels);
  divcam_shm_detach(consumer);
  return status;
}
