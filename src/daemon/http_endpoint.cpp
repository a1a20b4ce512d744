#include "divcam/daemon/http_endpoint.hpp"

#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <list>
#include <mutex>
#include <optional>
#include <utility>

#include "divcam/core/error.hpp"
#include "live_page.hpp"

namespace divcam::daemon {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

// Bytes of a request body (never read) discarded after the response before the connection
// is closed, so that the client reads the response instead of a reset.
constexpr std::size_t kMaxDrainBytes = 64 * 1024;

class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  Fd(Fd&& o) noexcept : fd_(std::exchange(o.fd_, -1)) {}
  Fd& operator=(Fd&& o) noexcept {
    std::swap(fd_, o.fd_);
    return *this;
  }
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }

 private:
  int fd_;
};

const char* reason(int status) {
  switch (status) {
    case 200: return "OK";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 413: return "Content Too Large";
    case 431: return "Request Header Fields Too Large";
    case 500: return "Internal Server Error";
    case 503: return "Service Unavailable";
    case 505: return "HTTP Version Not Supported";
    default: return "Bad Request";
  }
}

std::string response(int status, std::string_view type, std::string_view body, bool head) {
  std::string out = "HTTP/1.1 " + std::to_string(status) + " " + reason(status) + "\r\n";
  if (status == 405) out += "Allow: GET, HEAD\r\n";
  out += "Content-Type: " + std::string(type) + "\r\nContent-Length: " + std::to_string(body.size()) +
         "\r\nConnection: close\r\n\r\n";
  if (!head) out += body;
  return out;
}

std::string error_response(int status, bool head, std::string_view text = {}) {
  return response(status, "text/plain", text.empty() ? std::string(reason(status)) + "\n" : std::string(text), head);
}

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

bool equal_ignoring_case(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](unsigned char x, unsigned char y) {
           return std::tolower(x) == std::tolower(y);
         });
}

// The end of the request head (after its empty line), or npos.
std::size_t head_end(const std::string& in) {
  const auto crlf = in.find("\r\n\r\n");
  const auto lf = in.find("\n\n");
  if (crlf == std::string::npos && lf == std::string::npos) return std::string::npos;
  return crlf < lf ? crlf + 4 : lf + 2;
}

// The boundary between the parts of /stream: a string no JPEG part is read for.
constexpr std::string_view kStreamBoundary = "divcam-frame";

std::string stream_head() {
  return "HTTP/1.1 200 OK\r\nContent-Type: multipart/x-mixed-replace; boundary=" + std::string(kStreamBoundary) +
         "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n";
}

std::string stream_part(const std::vector<std::uint8_t>& jpeg) {
  std::string part = "--" + std::string(kStreamBoundary) +
                     "\r\nContent-Type: image/jpeg\r\nContent-Length: " + std::to_string(jpeg.size()) + "\r\n\r\n";
  part.append(reinterpret_cast<const char*>(jpeg.data()), jpeg.size());
  part += "\r\n";
  return part;
}

}  // namespace

HttpRequest parse_http_request(std::string_view head) {
  HttpRequest r;
  std::string_view line = head.substr(0, head.find('\n'));
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  const auto sp1 = line.find(' ');
  const auto sp2 = sp1 == std::string_view::npos ? sp1 : line.find(' ', sp1 + 1);
  if (sp2 == std::string_view::npos || line.find(' ', sp2 + 1) != std::string_view::npos) return r;
  const std::string_view method = line.substr(0, sp1);
  const std::string_view target = line.substr(sp1 + 1, sp2 - sp1 - 1);
  const std::string_view version = line.substr(sp2 + 1);
  if (!version.starts_with("HTTP/1.")) {
    r.status = version.starts_with("HTTP/") ? 505 : 400;
    return r;
  }
  r.head = method == "HEAD";
  if (method != "GET" && !r.head) {
    r.status = 405;
    return r;
  }
  if (target.empty() || target.front() != '/') return r;
  r.path = std::string(target.substr(0, target.find('?')));
  // A body is never read: a request that announces one is refused.
  for (std::size_t at = head.find('\n'); at != std::string_view::npos && at + 1 < head.size();) {
    const std::size_t next = head.find('\n', at + 1);
    const std::string_view header = head.substr(at + 1, next == std::string_view::npos ? next : next - at - 1);
    at = next;
    const auto colon = header.find(':');
    if (colon == std::string_view::npos) continue;
    const std::string_view name = header.substr(0, colon);
    const std::string_view value = trimmed(header.substr(colon + 1));
    if ((equal_ignoring_case(name, "content-length") && value != "0") ||
        equal_ignoring_case(name, "transfer-encoding")) {
      r.status = 413;
      return r;
    }
  }
  r.status = 200;
  return r;
}

struct HttpEndpoint::Server {
  enum class Phase { reading, snapshot, writing, draining, streaming };
  struct Connection {
    Fd fd;
    Phase phase = Phase::reading;
    Clock::time_point deadline;
    std::string in, out;
    std::size_t sent = 0;
    std::size_t drained = 0;
    bool head = false;
  };

  // A JPEG the fetch thread waits for (the handler blocks until the next frame).
  struct Fetch {
    std::function<std::vector<std::uint8_t>()> handler;
    bool wanted = false, in_flight = false, fetched = false;
    std::optional<std::vector<std::uint8_t>> jpeg;  // empty optional: the handler threw
  };
  enum FetchKind { kSnapshot, kStream };

  HttpHandlers handlers;
  HttpLimits limits;
  Fd listener;
  Fd wake{eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)};  // stop, or a JPEG is ready
  std::atomic<bool> stopping{false};
  std::list<Connection> connections;  // oldest first
  Clock::time_point next_stream_frame;

  // The fetch thread's hand-off.
  std::mutex mutex;
  std::condition_variable wanted_changed;
  std::array<Fetch, 2> fetches;
  std::thread fetch_thread;

  void signal_wake() {
    const std::uint64_t one = 1;
    [[maybe_unused]] const auto n = ::write(wake.get(), &one, sizeof one);
  }

  void fetch_loop() {
    std::unique_lock lock(mutex);
    for (;;) {
      wanted_changed.wait(lock, [&] { return stopping || fetches[kSnapshot].wanted || fetches[kStream].wanted; });
      if (stopping) return;
      Fetch& f = fetches[kSnapshot].wanted ? fetches[kSnapshot] : fetches[kStream];
      f.wanted = false;
      lock.unlock();
      std::optional<std::vector<std::uint8_t>> result;
      try {
        result = f.handler();
      } catch (const std::exception&) {
      }
      lock.lock();
      f.jpeg = std::move(result);
      f.fetched = true;
      signal_wake();
    }
  }

  void request(FetchKind kind) {
    std::lock_guard lock(mutex);
    Fetch& f = fetches[kind];
    if (f.in_flight) return;
    f.in_flight = f.wanted = true;
    wanted_changed.notify_one();
  }

  // The fetched JPEG, or nothing while it is still on its way.
  std::optional<std::optional<std::vector<std::uint8_t>>> take(FetchKind kind) {
    std::lock_guard lock(mutex);
    Fetch& f = fetches[kind];
    if (!f.fetched) return std::nullopt;
    f.fetched = f.in_flight = false;
    return std::move(f.jpeg);
  }

  void start_writing(Connection& c, std::string text) {
    c.out = std::move(text);
    c.phase = Phase::writing;
  }

  std::size_t stream_clients() const {
    return static_cast<std::size_t>(std::count_if(connections.begin(), connections.end(),
                                                  [](const Connection& c) { return c.phase == Phase::streaming; }));
  }

  void answer(Connection& c, std::size_t end) {
    const HttpRequest r = parse_http_request(std::string_view(c.in).substr(0, end));
    c.head = r.head;
    c.deadline = Clock::now() + limits.response_timeout;
    if (r.status != 200) return start_writing(c, error_response(r.status, r.head));
    try {
      if (r.path == "/metrics" && handlers.metrics)
        return start_writing(c, response(200, "text/plain; version=0.0.4", handlers.metrics(), r.head));
      if (r.path == "/status" && handlers.status)
        return start_writing(c, response(200, "application/json", handlers.status(), r.head));
      if (r.path == "/healthz" && handlers.health) {
        const std::optional<std::string> unwell = handlers.health();
        return start_writing(c, unwell ? error_response(503, r.head, *unwell + "\n")
                                       : response(200, "text/plain", "ok\n", r.head));
      }
      if (r.path == "/") return start_writing(c, response(200, "text/html; charset=utf-8", live_page(), r.head));
    } catch (const std::exception&) {
      return start_writing(c, error_response(500, r.head));
    }
    if (r.path == "/stream" && handlers.stream_frame) {
      if (r.head) return start_writing(c, stream_head());
      if (stream_clients() >= limits.max_stream_clients)
        return start_writing(c, error_response(503, false, "every stream slot is taken\n"));
      c.phase = Phase::streaming;
      c.out = stream_head();
      c.sent = 0;
      c.in.clear();
      return;
    }
    if (r.path != "/snapshot.jpg" || !handlers.snapshot) return start_writing(c, error_response(404, r.head));
    c.phase = Phase::snapshot;
    request(kSnapshot);
  }

  void deliver_snapshot() {
    const auto result = take(kSnapshot);
    if (!result) return;
    for (auto& c : connections) {
      if (c.phase != Phase::snapshot) continue;
      if (!*result) {
        start_writing(c, error_response(500, c.head));
      } else if ((*result)->empty()) {
        start_writing(c, error_response(503, c.head, "no frame has been published yet\n"));
      } else {
        start_writing(c, response(200, "image/jpeg",
                                  {reinterpret_cast<const char*>((*result)->data()), (*result)->size()}, c.head));
      }
    }
  }

  // The new part to every stream client that has taken the last one; the others skip it.
  void deliver_stream_frame() {
    const auto result = take(kStream);
    if (!result || !*result || (*result)->empty()) return;
    const std::string part = stream_part(**result);
    for (auto& c : connections) {
      if (c.phase != Phase::streaming || c.sent < c.out.size()) continue;
      c.out = part;
      c.sent = 0;
      c.deadline = Clock::now() + limits.response_timeout;
    }
  }

  // False when the connection is done with.
  bool serve(Connection& c, short events) {
    char buffer[4096];
    if (c.phase == Phase::reading && (events & (POLLIN | POLLHUP | POLLERR))) {
      const std::size_t room = std::min(sizeof buffer, limits.max_request_bytes + 4 - c.in.size());
      const ssize_t n = recv(c.fd.get(), buffer, room, 0);
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) return false;
      if (n > 0) c.in.append(buffer, static_cast<std::size_t>(n));
      const std::size_t end = head_end(c.in);
      if (end != std::string::npos && end <= limits.max_request_bytes + 4) {
        answer(c, end);
      } else if (c.in.size() > limits.max_request_bytes) {
        c.deadline = Clock::now() + limits.response_timeout;
        start_writing(c, error_response(431, false));
      }
    }
    if (c.phase == Phase::writing && (events & (POLLOUT | POLLHUP | POLLERR))) {
      if (events & (POLLHUP | POLLERR)) return false;
      const ssize_t n = send(c.fd.get(), c.out.data() + c.sent, c.out.size() - c.sent, MSG_NOSIGNAL);
      if (n < 0 && errno != EAGAIN && errno != EINTR) return false;
      if (n > 0) c.sent += static_cast<std::size_t>(n);
      if (c.sent == c.out.size()) {
        shutdown(c.fd.get(), SHUT_WR);
        c.phase = Phase::draining;
        c.out = {};
      }
      return true;
    }
    if (c.phase == Phase::streaming) {
      if (events & (POLLHUP | POLLERR)) return false;
      if (events & POLLIN) {  // the client has nothing to say: its bytes are counted and dropped
        const ssize_t n = recv(c.fd.get(), buffer, sizeof buffer, 0);
        if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) return false;
        if (n > 0) c.drained += static_cast<std::size_t>(n);
        if (c.drained > kMaxDrainBytes) return false;
      }
      if ((events & POLLOUT) && c.sent < c.out.size()) {
        const ssize_t n = send(c.fd.get(), c.out.data() + c.sent, c.out.size() - c.sent, MSG_NOSIGNAL);
        if (n < 0 && errno != EAGAIN && errno != EINTR) return false;
        if (n > 0) c.sent += static_cast<std::size_t>(n);
        if (c.sent == c.out.size()) c.deadline = Clock::time_point::max();  // waits for the next frame
      }
      return true;
    }
    if (c.phase == Phase::draining && (events & (POLLIN | POLLHUP | POLLERR))) {
      const ssize_t n = recv(c.fd.get(), buffer, sizeof buffer, 0);
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) return false;
      if (n > 0) c.drained += static_cast<std::size_t>(n);
      return c.drained <= kMaxDrainBytes;
    }
    return true;
  }

  void accept_all() {
    for (;;) {
      Fd fd(accept4(listener.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC));
      if (fd.get() < 0) return;  // none left, or a transient error: poll() says when to try again
      if (connections.size() >= limits.max_connections) {
        const auto oldest = std::find_if(connections.begin(), connections.end(),
                                         [](const Connection& c) { return c.phase == Phase::reading; });
        if (oldest == connections.end()) continue;  // every slot is being answered: refused
        connections.erase(oldest);
      }
      Connection c;
      c.fd = std::move(fd);
      c.deadline = Clock::now() + limits.request_timeout;
      connections.push_back(std::move(c));
    }
  }

  static short events_of(const Connection& c) {
    switch (c.phase) {
      case Phase::writing: return POLLOUT;
      case Phase::snapshot: return 0;
      case Phase::streaming: return static_cast<short>(POLLIN | (c.sent < c.out.size() ? POLLOUT : 0));
      default: return POLLIN;
    }
  }

  void run() {
    std::vector<pollfd> fds;
    while (!stopping) {
      fds.assign({{listener.get(), POLLIN, 0}, {wake.get(), POLLIN, 0}});
      auto next = Clock::now() + 1s;
      if (stream_clients() > 0) {
        if (Clock::now() >= next_stream_frame) {
          request(kStream);
          next_stream_frame = Clock::now() + limits.stream_period;
        }
        next = std::min(next, next_stream_frame);
      }
      for (const auto& c : connections) {
        fds.push_back({c.fd.get(), events_of(c), 0});
        next = std::min(next, c.deadline);
      }
      const auto wait = std::chrono::ceil<std::chrono::milliseconds>(next - Clock::now());
      if (poll(fds.data(), fds.size(), static_cast<int>(std::max<long>(0, wait.count()))) < 0 && errno != EINTR) {
        spdlog::error("HTTP endpoint stopped: poll: {}", std::strerror(errno));
        return;
      }
      if (stopping) return;
      if (fds[1].revents) {
        std::uint64_t count = 0;
        [[maybe_unused]] const auto n = ::read(wake.get(), &count, sizeof count);
        deliver_snapshot();
        deliver_stream_frame();
      }
      const auto now = Clock::now();
      std::size_t i = 2;
      for (auto it = connections.begin(); it != connections.end(); ++i) {
        const bool keep = serve(*it, fds[i].revents) && now < it->deadline;
        it = keep ? std::next(it) : connections.erase(it);
      }
      if (fds[0].revents & POLLIN) accept_all();
    }
  }
};

HttpEndpoint::HttpEndpoint(const std::string& address, int port, HttpHandlers handlers, HttpLimits limits)
    : server_(std::make_unique<Server>()) {
  server_->handlers = std::move(handlers);
  server_->limits = limits;
  const std::string where = address + ":" + std::to_string(port);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICHOST | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  if (getaddrinfo(address.c_str(), std::to_string(port).c_str(), &hints, &found) != 0 || found == nullptr)
    throw Error("cannot bind the HTTP endpoint to " + where + ": not a numeric IPv4 or IPv6 address");
  const std::unique_ptr<addrinfo, decltype(&freeaddrinfo)> info(found, freeaddrinfo);
  Fd fd(socket(found->ai_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  // SO_REUSEADDR only: SO_REUSEPORT would let a second daemon silently share the port and
  // answer half the scrapes.
  const int yes = 1;
  if (fd.get() < 0 || setsockopt(fd.get(), SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes) != 0 ||
      bind(fd.get(), found->ai_addr, found->ai_addrlen) != 0 || listen(fd.get(), 64) != 0)
    throw Error("cannot bind the HTTP endpoint to " + where + ": " + std::strerror(errno));
  sockaddr_storage bound{};
  socklen_t length = sizeof bound;
  getsockname(fd.get(), reinterpret_cast<sockaddr*>(&bound), &length);
  port_ = ntohs(bound.ss_family == AF_INET6 ? reinterpret_cast<sockaddr_in6*>(&bound)->sin6_port
                                             : reinterpret_cast<sockaddr_in*>(&bound)->sin_port);
  server_->listener = std::move(fd);
  server_->fetches[Server::kSnapshot].handler = server_->handlers.snapshot;
  server_->fetches[Server::kStream].handler = server_->handlers.stream_frame;
  server_->fetch_thread = std::thread([s = server_.get()] { s->fetch_loop(); });
  thread_ = std::thread([s = server_.get()] { s->run(); });
}

HttpEndpoint::~HttpEndpoint() {
  {
    std::lock_guard lock(server_->mutex);
    server_->stopping = true;
    server_->wanted_changed.notify_all();
  }
  server_->signal_wake();
  thread_.join();
  server_->fetch_thread.join();
}

}  // namespace divcam::daemon
