#pragma once

#include <string>

namespace divcam::daemon {

// Logs to stderr through spdlog. Under systemd (stderr connected to the journal, i.e.
// $JOURNAL_STREAM set) each line starts with its sd-daemon(3) priority "<N>", so
// journald files it at the right level; on a terminal lines are plain.
void setup_logging(const std::string& level);

}  // namespace divcam::daemon
