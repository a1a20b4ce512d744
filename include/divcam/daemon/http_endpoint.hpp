// The daemon's HTTP endpoints: /metrics (Prometheus text), /status (JSON) and
// /snapshot.jpg (the latest undistorted frame). Served on its own thread by cpp-httplib,
// bound to the configured address (127.0.0.1 by default: nothing is exposed unasked).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace httplib {
class Server;
}

namespace divcam::daemon {

struct HttpHandlers {
  std::function<std::string()> metrics;                 // Prometheus text
  std::function<std::string()> status;                  // a JSON object
  std::function<std::vector<std::uint8_t>()> snapshot;  // JPEG bytes; empty: no frame yet
};

class HttpEndpoint {
 public:
  // Binds at once (port 0 picks a free port) and throws divcam::Error when it cannot.
  HttpEndpoint(const std::string& address, int port, HttpHandlers handlers);
  ~HttpEndpoint();
  HttpEndpoint(const HttpEndpoint&) = delete;
  HttpEndpoint& operator=(const HttpEndpoint&) = delete;

  int port() const { return port_; }

 private:
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
  int port_ = 0;
};

}  // namespace divcam::daemon
