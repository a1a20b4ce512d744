// Progress of long work on stderr: one line rewritten in place ("\r") when stderr is a
// terminal, at most four times a second; nothing when it is a file or a pipe (a log, CI),
// which get the command's summary line alone.
#pragma once

#include <chrono>
#include <string>

namespace divcam::cli {

class Progress {
 public:
  Progress();
  ~Progress() { end(); }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // The line now, if the last one is a quarter of a second old (`text` is made only then).
  template <typename Text>
  void update(Text&& text) {
    if (!terminal_) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(250)) return;
    last_ = now;
    show(text());
  }
  // Ends the line, before the command's own output on stderr.
  void end();

 private:
  void show(const std::string& line);

  bool terminal_;
  bool shown_ = false;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace divcam::cli
