// A producer process publishing pattern frames (tests/shm/pattern.h) for consumers in
// other processes and languages.
// Usage: shm_test_producer NAME FRAMES PERIOD_US WIDTH HEIGHT SLOTS FORMAT
// Prints "ready EPOCH" once the segment exists, publishes after a line on stdin, prints
// "done", and exits (keeping the segment, as the daemon does) after another line.
#include <chrono>
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <thread>

#include "../pattern.h"
#include "divcam/image/pixel_format.hpp"
#include "divcam/shm/producer.hpp"

int main(int argc, char** argv) {
  if (argc != 8) {
    std::cerr << "usage: " << argv[0] << " NAME FRAMES PERIOD_US WIDTH HEIGHT SLOTS FORMAT\n";
    return 1;
  }
  try {
    divcam::shm::ProducerConfig config;
    config.width = std::stoi(argv[4]);
    config.height = std::stoi(argv[5]);
    config.slots = static_cast<std::uint32_t>(std::stoul(argv[6]));
    const auto format = divcam::image::parse_pixel_format(argv[7]);
    if (!format) throw std::runtime_error(std::string("unknown format ") + argv[7]);
    config.format = *format;
    auto producer = divcam::shm::Producer::create(argv[1], config);
    std::cout << "ready " << producer.epoch() << std::endl;
    std::string line;
    std::getline(std::cin, line);
    const long frames = std::stol(argv[2]);
    const auto period = std::chrono::microseconds(std::stol(argv[3]));
    for (long i = 0; i < frames; ++i) {
      const auto slot = producer.begin_frame();
      const std::uint64_t s = slot.sequence;
      fill_pattern(slot.pixels, slot.capacity, s);
      producer.commit_frame({pattern_capture_ns(s), s + 1000, pattern_alpha(s), 0, pattern_geometry(s)},
                            pattern_measurement(s));
      std::this_thread::sleep_for(period);
    }
    std::cout << "done" << std::endl;
    std::getline(std::cin, line);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "shm_test_producer: " << e.what() << '\n';
    return 1;
  }
}
