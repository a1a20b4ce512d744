// The C++ consumer of a divcam camera's shared-memory frames, built against the installed
// libdivcam-shm: shm_consumer_cpp NAME [FRAMES]. Prints the line of the C example
// (shm_consumer.c) per frame, its size from the pixels' view.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include <divcam/shm/consumer.hpp>

int main(int argc, char** argv) try {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: %s NAME [FRAMES]\n", argv[0]);
    return 1;
  }
  const long frames = argc > 2 ? std::atol(argv[2]) : 10;
  using namespace std::chrono_literals;
  divcam::shm::Consumer consumer = divcam::shm::Consumer::attach(argv[1], 20s);
  divcam::shm::ReceivedFrame received;
  for (long i = 0; i < frames; ++i) {
    if (!consumer.next(received, 20s)) {
      std::fprintf(stderr, "shm_consumer_cpp: no frame within 20 s\n");
      return 2;
    }
    const divcam::image::FrameView view = received.view();  // throws for pixels that do not fit
    const divcam_shm_frame& f = received.frame;
    const divcam_shm_geometry& g = f.geometry;
    const std::string fourcc(reinterpret_cast<const char*>(&f.fourcc), 4);
    std::printf("sequence=%llu missed=%llu size=%dx%d stride=%zu format=%s pixel_bytes=%zu "
                "alpha=%.17g scale=%.17g pixels_per_unit=%.17g principal=%.17g,%.17g "
                "focal_c=%.17g source=%ux%u distance_valid=%d distance_m=%.17g\n",
                static_cast<unsigned long long>(f.sequence),
                static_cast<unsigned long long>(received.missed), view.width, view.height,
                view.stride, fourcc.c_str(), view.data.size(), f.alpha, g.scale, g.pixels_per_unit,
                g.principal_x, g.principal_y, g.focal_c, g.source_width, g.source_height,
                (f.measurement.flags & DIVCAM_SHM_MEAS_DISTANCE_VALID) != 0, f.measurement.distance_m);
    std::fflush(stdout);
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "shm_consumer_cpp: %s\n", e.what());
  return 1;
}
