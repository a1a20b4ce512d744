#include "divcam/daemon/http_endpoint.hpp"

#include <httplib.h>

#include "divcam/core/error.hpp"

namespace divcam::daemon {

HttpEndpoint::HttpEndpoint(const std::string& address, int port, HttpHandlers handlers)
    : server_(std::make_unique<httplib::Server>()) {
  // SO_REUSEADDR only: cpp-httplib's default also sets SO_REUSEPORT, which would let a
  // second daemon silently share the port and answer half the scrapes.
  server_->set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  server_->Get("/metrics", [h = handlers.metrics](const httplib::Request&, httplib::Response& r) {
    r.set_content(h(), "text/plain; version=0.0.4");
  });
  server_->Get("/status", [h = handlers.status](const httplib::Request&, httplib::Response& r) {
    r.set_content(h(), "application/json");
  });
  server_->Get("/snapshot.jpg",
               [h = handlers.snapshot](const httplib::Request&, httplib::Response& r) {
                 const auto jpeg = h();
                 if (jpeg.empty()) {
                   r.status = 503;
                   r.set_content("no frame has been published yet\n", "text/plain");
                   return;
                 }
                 r.set_content(reinterpret_cast<const char*>(jpeg.data()), jpeg.size(),
                               "image/jpeg");
               });

  port_ = port == 0 ? server_->bind_to_any_port(address) : port;
  const bool bound = port == 0 ? port_ > 0 : server_->bind_to_port(address, port);
  if (!bound)
    throw Error("cannot bind the HTTP endpoint to " + address + ":" + std::to_string(port) +
                " (address in use or not local?)");
  thread_ = std::thread([this] { server_->listen_after_bind(); });
  // stop() is a no-op until the server runs; wait so that the destructor cannot miss it.
  while (!server_->is_running()) std::this_thread::yield();
}

HttpEndpoint::~HttpEndpoint() {
  server_->stop();
  if (thread_.joinable()) thread_.join();
}

}  // namespace divcam::daemon
