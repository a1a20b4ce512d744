// The HTTP endpoints answer over a real loopback socket, also to hostile clients.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <optional>
#include <thread>

#include "divcam/core/error.hpp"
#include "divcam/daemon/http_endpoint.hpp"
#include "raw_client.hpp"

namespace divcam::daemon {
namespace {

TEST(HttpEndpoint, ServesMetricsStatusAndSnapshot) {
  std::vector<std::uint8_t> jpeg;
  HttpHandlers handlers;
  handlers.metrics = [] { return std::string("divcam_frames_published_total 3\n"); };
  handlers.status = [] { return std::string(R"({"fps":30})"); };
  handlers.snapshot = [&] { return jpeg; };
  HttpEndpoint endpoint("127.0.0.1", 0, handlers);
  ASSERT_GT(endpoint.port(), 0);
  httplib::Client client("127.0.0.1", endpoint.port());

  auto metrics = client.Get("/metrics");
  ASSERT_TRUE(metrics);
  EXPECT_EQ(metrics->status, 200);
  EXPECT_EQ(metrics->body, "divcam_frames_published_total 3\n");

  auto status = client.Get("/status");
  ASSERT_TRUE(status);
  EXPECT_EQ(status->get_header_value("Content-Type"), "application/json");
  EXPECT_EQ(status->body, R"({"fps":30})");

  auto none = client.Get("/snapshot.jpg");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 503);  // nothing published yet

  jpeg = {0xFF, 0xD8, 0xFF, 0xD9};
  auto snapshot = client.Get("/snapshot.jpg");
  ASSERT_TRUE(snapshot);
  EXPECT_EQ(snapshot->status, 200);
  EXPECT_EQ(snapshot->body.size(), 4u);

  EXPECT_EQ(client.Get("/nothing")->status, 404);
}

TEST(HttpEndpoint, ABusyPortIsAClearError) {
  HttpEndpoint first("127.0.0.1", 0, {});
  try {
    HttpEndpoint second("127.0.0.1", first.port(), {});
    FAIL() << "binding a busy port must fail";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot bind"), std::string::npos);
  }
}

using namespace std::chrono_literals;

HttpHandlers counting_handlers() {
  HttpHandlers handlers;
  handlers.metrics = [] { return std::string("divcam_frames_published_total 3\n"); };
  handlers.status = [] { return std::string("{}"); };
  handlers.snapshot = [] { return std::vector<std::uint8_t>{0xFF, 0xD8, 0xFF, 0xD9}; };
  return handlers;
}

TEST(HttpEndpoint, ServesOnlyGetAndHeadWithoutABody) {
  HttpEndpoint endpoint("127.0.0.1", 0, counting_handlers());
  RawClient post(endpoint.port());
  // A 200 MB upload is announced, never read.
  post.send_text("POST /metrics HTTP/1.1\r\nHost: x\r\nContent-Length: 200000000\r\n\r\n");
  post.send_text(std::string(64 * 1024, 'x'));
  EXPECT_EQ(post.receive(2s).rfind("HTTP/1.1 405 Method Not Allowed\r\nAllow: GET, HEAD\r\n", 0), 0u);

  EXPECT_EQ(RawClient::exchange(endpoint.port(), "GET /metrics HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n", 2s)
                .rfind("HTTP/1.1 413", 0),
            0u);

  RawClient head(endpoint.port());
  head.send_text("HEAD /metrics?x=1 HTTP/1.0\r\n\r\n");
  const std::string answer = head.receive(2s);
  EXPECT_EQ(answer.rfind("HTTP/1.1 200 OK\r\n", 0), 0u) << answer;
  EXPECT_NE(answer.find("Content-Length: 32\r\n"), std::string::npos) << answer;
  EXPECT_EQ(answer.substr(answer.size() - 4), "\r\n\r\n");  // the headers alone
  EXPECT_TRUE(head.closed());
}

TEST(HttpEndpoint, AnOversizedRequestHeadIsRefused) {
  HttpLimits limits;
  limits.max_request_bytes = 1024;
  HttpEndpoint endpoint("127.0.0.1", 0, counting_handlers(), limits);
  RawClient client(endpoint.port());
  client.send_text("GET /metrics HTTP/1.1\r\nX-Filler: " + std::string(4096, 'a'));
  EXPECT_EQ(client.receive(2s).rfind("HTTP/1.1 431", 0), 0u);
}

TEST(HttpEndpoint, ASlowClientIsCutOffAtTheRequestTimeout) {
  HttpLimits limits;
  limits.request_timeout = 200ms;
  HttpEndpoint endpoint("127.0.0.1", 0, counting_handlers(), limits);
  RawClient slow(endpoint.port());
  slow.send_text("GET /met");
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(slow.receive(3s), "");
  EXPECT_TRUE(slow.closed());
  EXPECT_LT(std::chrono::steady_clock::now() - start, 1s);
}

// More slow clients than connection slots, each trickling a byte: /metrics and /status
// still answer at once, every time.
TEST(HttpEndpoint, MetricsStayReachableUnderASlowClientFlood) {
  HttpLimits limits;
  limits.max_connections = 8;
  HttpEndpoint endpoint("127.0.0.1", 0, counting_handlers(), limits);
  std::vector<std::unique_ptr<RawClient>> flood;
  for (int i = 0; i < 24; ++i) {
    flood.push_back(std::make_unique<RawClient>(endpoint.port()));
    flood.back()->send_text("G");
  }
  httplib::Client client("127.0.0.1", endpoint.port());
  client.set_connection_timeout(1s);
  client.set_read_timeout(1s);
  for (int round = 0; round < 5; ++round) {
    for (auto& slow : flood) slow->send_text("E");
    const auto start = std::chrono::steady_clock::now();
    auto metrics = client.Get("/metrics");
    ASSERT_TRUE(metrics) << "round " << round;
    EXPECT_EQ(metrics->status, 200);
    auto status = client.Get("/status");
    ASSERT_TRUE(status) << "round " << round;
    EXPECT_EQ(status->body, "{}");
    EXPECT_LT(std::chrono::steady_clock::now() - start, 500ms);
  }
}

// The parts of a multipart/x-mixed-replace body: each part's bytes, by its Content-Length.
std::vector<std::string> stream_parts(const std::string& bytes) {
  std::vector<std::string> parts;
  const std::string boundary = "--divcam-frame\r\n";
  for (std::size_t at = bytes.find(boundary); at != std::string::npos; at = bytes.find(boundary, at)) {
    const std::size_t body = bytes.find("\r\n\r\n", at);
    const std::size_t length = bytes.find("Content-Length: ", at);
    if (body == std::string::npos || length == std::string::npos || length > body) break;
    const std::size_t size = std::stoul(bytes.substr(length + 16, body - length - 16));
    if (body + 4 + size + 2 > bytes.size()) break;  // the part's tail has not come yet
    parts.push_back(bytes.substr(body + 4, size));
    EXPECT_EQ(bytes.substr(body + 4 + size, 2), "\r\n");
    at = body + 4 + size;
  }
  return parts;
}

// A stream handler whose n-th JPEG is `size` bytes that carry n.
struct NumberedFrames {
  std::size_t size = 8;
  std::atomic<int> made{0};
  std::vector<std::uint8_t> next() {
    std::vector<std::uint8_t> jpeg(size, 0);
    jpeg[0] = 0xFF;
    jpeg[1] = 0xD8;
    jpeg[2] = static_cast<std::uint8_t>(made++);
    return jpeg;
  }
};

TEST(HttpEndpoint, StreamsEveryClientTheNewestFramesAsMultipartJpeg) {
  NumberedFrames frames;
  HttpHandlers handlers = counting_handlers();
  handlers.stream_frame = [&] { return frames.next(); };
  HttpLimits limits;
  limits.stream_period = 20ms;
  HttpEndpoint endpoint("127.0.0.1", 0, handlers, limits);
  RawClient first(endpoint.port()), second(endpoint.port());
  first.send_text("GET /stream HTTP/1.1\r\n\r\n");
  second.send_text("GET /stream HTTP/1.1\r\n\r\n");
  const std::string a = first.receive(500ms), b = second.receive(500ms);
  EXPECT_EQ(a.rfind("HTTP/1.1 200 OK\r\nContent-Type: multipart/x-mixed-replace; boundary=divcam-frame\r\n", 0), 0u)
      << a.substr(0, 200);
  EXPECT_FALSE(first.closed());
  for (const std::string* bytes : {&a, &b}) {
    const auto parts = stream_parts(*bytes);
    ASSERT_GE(parts.size(), 5u) << "500 ms at 50 frames a second";
    for (std::size_t i = 0; i < parts.size(); ++i) {
      ASSERT_EQ(parts[i].size(), frames.size);
      EXPECT_EQ(parts[i].substr(0, 2), "\xFF\xD8");
      if (i > 0) {
        EXPECT_EQ(static_cast<std::uint8_t>(parts[i][2]), static_cast<std::uint8_t>(parts[i - 1][2] + 1));
      }
    }
  }
  // One fetch for both clients: they see the same frames.
  std::size_t shared = 0;
  for (const auto& part : stream_parts(a)) {
    const auto other = stream_parts(b);
    shared += std::count(other.begin(), other.end(), part);
  }
  EXPECT_GE(shared, 5u);
}

// A viewer that stops reading holds no more than the frame it has not taken, is closed
// after response_timeout, and the others keep their frames meanwhile.
TEST(HttpEndpoint, AStreamClientThatStopsReadingSkipsFramesAndIsClosed) {
  NumberedFrames frames;
  frames.size = 4 << 20;  // more than the socket buffers hold
  HttpHandlers handlers = counting_handlers();
  handlers.stream_frame = [&] { return frames.next(); };
  HttpLimits limits;
  limits.stream_period = 20ms;
  limits.response_timeout = 300ms;
  HttpEndpoint endpoint("127.0.0.1", 0, handlers, limits);
  RawClient stalled(endpoint.port());
  stalled.send_text("GET /stream HTTP/1.1\r\n\r\n");
  std::this_thread::sleep_for(100ms);
  RawClient watching(endpoint.port());
  watching.send_text("GET /stream HTTP/1.1\r\n\r\n");
  std::string seen;
  const auto start = std::chrono::steady_clock::now();
  while (stream_parts(seen).size() < 3 && std::chrono::steady_clock::now() - start < 5s) seen += watching.receive(50ms);
  EXPECT_GE(stream_parts(seen).size(), 3u) << "the watching client gets frames while the other stalls";
  std::this_thread::sleep_for(500ms);
  std::size_t stalled_bytes = 0;
  while (!stalled.closed() && std::chrono::steady_clock::now() - start < 10s) stalled_bytes += stalled.receive(1s).size();
  EXPECT_TRUE(stalled.closed()) << "closed after it took no frame for response_timeout";
  EXPECT_LT(stalled_bytes, 3 * frames.size) << "it got at most the frames it was taking, never a queue";
}

TEST(HttpEndpoint, StreamSlotsAreLimitedAndHeadSendsTheHeadAlone) {
  NumberedFrames frames;
  HttpHandlers handlers = counting_handlers();
  handlers.stream_frame = [&] { return frames.next(); };
  HttpLimits limits;
  limits.max_stream_clients = 1;
  HttpEndpoint endpoint("127.0.0.1", 0, handlers, limits);
  RawClient first(endpoint.port());
  first.send_text("GET /stream HTTP/1.1\r\n\r\n");
  EXPECT_EQ(first.receive(300ms).rfind("HTTP/1.1 200 OK\r\n", 0), 0u);
  const std::string refused = RawClient::exchange(endpoint.port(), "GET /stream HTTP/1.1\r\n\r\n", 2s);
  EXPECT_EQ(refused.rfind("HTTP/1.1 503", 0), 0u) << refused;
  EXPECT_NE(refused.find("every stream slot is taken"), std::string::npos) << refused;
  RawClient head(endpoint.port());
  head.send_text("HEAD /stream HTTP/1.1\r\n\r\n");
  const std::string answer = head.receive(2s);
  EXPECT_EQ(answer.rfind("HTTP/1.1 200 OK\r\nContent-Type: multipart/x-mixed-replace", 0), 0u) << answer;
  EXPECT_EQ(answer.substr(answer.size() - 4), "\r\n\r\n");
  EXPECT_TRUE(head.closed());
}

TEST(HttpEndpoint, HealthzSaysOkOrWhyNot) {
  std::optional<std::string> unwell;
  HttpHandlers handlers = counting_handlers();
  handlers.health = [&] { return unwell; };
  HttpEndpoint endpoint("127.0.0.1", 0, handlers);
  httplib::Client client("127.0.0.1", endpoint.port());
  auto ok = client.Get("/healthz");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200);
  EXPECT_EQ(ok->body, "ok\n");
  unwell = "no frame published for 3.0 s";
  auto sick = client.Get("/healthz");
  ASSERT_TRUE(sick);
  EXPECT_EQ(sick->status, 503);
  EXPECT_EQ(sick->body, "no frame published for 3.0 s\n");
}

TEST(HttpEndpoint, ThePageShowsTheStreamBesideTheStatus) {
  HttpEndpoint endpoint("127.0.0.1", 0, counting_handlers());
  httplib::Client client("127.0.0.1", endpoint.port());
  auto page = client.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_EQ(page->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_NE(page->body.find(R"(<img id="stream" src="/stream")"), std::string::npos);
  EXPECT_NE(page->body.find(R"(fetch("/status")"), std::string::npos);
  EXPECT_EQ(page->body.find("http"), std::string::npos) << "nothing fetched from elsewhere";
  // Without a stream handler there is no stream.
  EXPECT_EQ(client.Get("/stream")->status, 404);
}

TEST(HttpEndpoint, ParsesTheRequestLineStrictly) {
  EXPECT_EQ(parse_http_request("GET /status?full=1 HTTP/1.1\r\nHost: a\r\n\r\n").path, "/status");
  EXPECT_EQ(parse_http_request("GET /status HTTP/1.1\r\nContent-Length: 0\r\n\r\n").status, 200);
  EXPECT_EQ(parse_http_request("GET /status HTTP/2.0\r\n\r\n").status, 505);
  EXPECT_EQ(parse_http_request("GET  /status HTTP/1.1\r\n\r\n").status, 400);
  EXPECT_EQ(parse_http_request("GET status HTTP/1.1\r\n\r\n").status, 400);
  EXPECT_EQ(parse_http_request("DELETE /status HTTP/1.1\r\n\r\n").status, 405);
  EXPECT_EQ(parse_http_request("GET / HTTP/1.1\r\ncontent-LENGTH: 5\r\n\r\n").status, 413);
  EXPECT_EQ(parse_http_request("").status, 400);
}

}  // namespace
}  // namespace divcam::daemon
