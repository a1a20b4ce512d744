// The page at / of the daemon's HTTP endpoint: /stream beside /status (alpha, fps, drops
// and the track distance with a plot of its last minute), for a person at a browser.
#pragma once

#include <string_view>

namespace divcam::daemon {

std::string_view live_page();

}  // namespace divcam::daemon
