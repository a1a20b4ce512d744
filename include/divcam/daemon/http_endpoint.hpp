// The daemon's HTTP endpoints, bound to the configured address (127.0.0.1 by default:
// nothing is exposed unasked): /metrics (Prometheus text), /status (JSON), /healthz,
// /snapshot.jpg (the next undistorted frame), /stream (the undistorted frames as a
// multipart MJPEG stream) and / (a page showing the stream beside the status).
//
// One thread serves every connection with poll(), so a slow or hostile client costs a
// connection slot and a bounded buffer, never a thread: a request is one GET or HEAD
// without a body and its head must fit `max_request_bytes` and arrive within
// `request_timeout`; every response but the stream's closes the connection. When all
// slots are taken, a new connection pushes out the oldest one still sending its request,
// so a scraper gets through a flood of slow clients. A stream client gets the newest frame
// when it has taken the last one, so a slow viewer skips frames and never queues them, and
// one that takes no frame for `response_timeout` is closed. JPEGs, which wait for the next
// frame, are fetched on a second thread: once for all requests waiting for a snapshot,
// once per `stream_period` for all stream clients.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace divcam::daemon {

// Each is called on the endpoint's threads; an exception answers 500. A missing handler's
// path is not served (404).
struct HttpHandlers {
  std::function<std::string()> metrics;                     // Prometheus text
  std::function<std::string()> status;                      // a JSON object
  std::function<std::vector<std::uint8_t>()> snapshot;      // JPEG bytes; empty: no frame yet
  std::function<std::vector<std::uint8_t>()> stream_frame;  // the same at the stream's size
  std::function<std::optional<std::string>()> health;       // why the node is unwell, or nothing
};

// What the endpoint reads of a request head (the bytes up to the empty line): the
// response status it calls for (200 when it may be served) and the path without the query.
struct HttpRequest {
  int status = 400;
  bool head = false;  // HEAD: the response without its body
  std::string path;
};
HttpRequest parse_http_request(std::string_view head);

struct HttpLimits {
  std::size_t max_request_bytes = 8192;  // request line and headers
  std::size_t max_connections = 32;
  std::chrono::milliseconds request_timeout{2000};   // from accepting to the request's end
  std::chrono::milliseconds response_timeout{5000};  // from the request's end to the response's
  std::size_t max_stream_clients = 4;
  std::chrono::milliseconds stream_period{200};  // between two frames of /stream
};

class HttpEndpoint {
 public:
  // Binds at once (port 0 picks a free port) and throws divcam::Error when it cannot.
  HttpEndpoint(const std::string& address, int port, HttpHandlers handlers, HttpLimits limits = {});
  ~HttpEndpoint();
  HttpEndpoint(const HttpEndpoint&) = delete;
  HttpEndpoint& operator=(const HttpEndpoint&) = delete;

  int port() const { return port_; }

 private:
  struct Server;
  std::unique_ptr<Server> server_;
  std::thread thread_;
  int port_ = 0;
};

}  // namespace divcam::daemon
