#include "progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace divcam::cli {

Progress::Progress() : terminal_(isatty(STDERR_FILENO) == 1) {}

void Progress::end() {
  if (shown_) std::fputc('\n', stderr);
  shown_ = false;
}

void Progress::show(const std::string& line) {
  // "\033[K" clears what a longer line before left.
  std::fprintf(stderr, "\r%s\033[K", line.c_str());
  std::fflush(stderr);
  shown_ = true;
}

}  // namespace divcam::cli
