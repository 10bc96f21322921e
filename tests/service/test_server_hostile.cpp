// Malformed and hostile HTTP: raw TCP sockets to a real server on 127.0.0.1. Whatever a client
// sends, the server answers or closes, never crashes, never stalls for the others.
#include "server_fixture.hpp"

#include <unistd.h>

using namespace actiond;
using namespace actiond::service;
using actiond::test::http_get;
using actiond::test::raw_request;

namespace {
bool healthy(int port) { return http_get(port, "/api/v1/tracks").status == 200; }
}  // namespace

TEST_CASE("hostile HTTP: garbage, oversized headers, bad encodings") {
  auto p = test::loopback_params("hostile_garbage");
  p.max_header_bytes = 4096;
  Server server(p);
  server.start();
  const int port = server.port();

  std::string binary;
  for (int i = 0; i < 2000; ++i) binary.push_back(char((i * 7919) & 0xFF));
  const std::vector<std::string> junk = {
      "\r\n\r\n",
      "GARBAGE\r\n\r\n",
      "GET\r\n\r\n",
      "GET / HTTP/9.9\r\n\r\n",
      "GET /api/v1/tracks HTTP/1.1\r\nHost: x\r\nContent-Length: -5\r\n\r\n",
      "GET /api/v1/tracks HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\nzzzz\r\n",
      "GET /api/v1/events?since=%zz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n",
      "GET /api/v1/events?%00=1 HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n",
      "GET /api/v1/%2e%2e/%2e%2e/etc/passwd HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n",
      "GET /api/v1/tracks HTTP/1.1\r\nBad Header Line\r\n\r\n",
      std::string("GET /api/v1/tracks HTTP/1.1\r\nHost: \0\0\0\r\n\r\n", 40),
      binary,
  };
  for (const auto& bytes : junk) {
    auto r = raw_request(port, bytes, 3000);
    // Answered with a client error, or simply closed; never a 2xx for nonsense, never a 5xx but
    // 505 for an HTTP version we do not serve (HTTP/9.9).
    CHECK((r.status == 0 || (r.status >= 400 && r.status < 500) || r.status == 505));
  }
  // Headers beyond max_header_bytes, a request line beyond it, many small headers.
  auto huge = raw_request(port, "GET /api/v1/tracks HTTP/1.1\r\nHost: x\r\nX-Big: " + std::string(20000, 'a') + "\r\n\r\n");
  CHECK((huge.status == 0 || huge.status == 400 || huge.status == 413 || huge.status == 431));
  auto line = raw_request(port, "GET /" + std::string(20000, 'a') + " HTTP/1.1\r\n\r\n");
  CHECK((line.status == 0 || line.status >= 400));
  std::string many = "GET /api/v1/tracks HTTP/1.1\r\nHost: x\r\n";
  for (int i = 0; i < 2000; ++i) many += "X-" + std::to_string(i) + ": v\r\n";
  auto m = raw_request(port, many + "\r\n");
  CHECK((m.status == 0 || m.status >= 400));
  CHECK(healthy(port));
  // Pipelined requests on one connection are answered in order.
  auto two = raw_request(port, "GET /api/v1/tracks HTTP/1.1\r\nHost: x\r\n\r\nGET /api/v1/nope HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  CHECK(two.status == 200);
  CHECK(two.raw.find("HTTP/1.1 404") != std::string::npos);
}

TEST_CASE("hostile HTTP: slowloris-style partial requests are cut off and do not stall others") {
  auto p = test::loopback_params("hostile_slowloris");
  p.request_timeout_s = 1;
  Server server(p);
  server.start();
  const int port = server.port();
  // Ten clients that send a partial request and then one byte every 200 ms (each byte
  // restarts evhttp's own timeouts; ours does not restart).
  std::vector<int> slow;
  for (int i = 0; i < 10; ++i) {
    int fd = test::connect_loopback(port);
    test::send_all(fd, "GET /api/v1/tracks HTTP/1.1\r\nHost: x\r\n");
    slow.push_back(fd);
  }
  CHECK(healthy(port));  // others are served meanwhile
  std::vector<bool> closed(slow.size(), false);
  auto start = std::chrono::steady_clock::now();
  size_t n_closed = 0;
  while (n_closed < slow.size() && std::chrono::steady_clock::now() - start < std::chrono::seconds(6)) {
    for (size_t i = 0; i < slow.size(); ++i) {
      if (closed[i]) continue;
      if (!test::send_all(slow[i], "X") || test::closed_by_peer(slow[i], 20)) closed[i] = true, ++n_closed;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  CHECK(n_closed == slow.size());
  for (int fd : slow) ::close(fd);
  CHECK(healthy(port));
  // An idle connection that never sends anything is closed too.
  int idle = test::connect_loopback(port);
  CHECK(test::closed_by_peer(idle, 4000));
  ::close(idle);
}

TEST_CASE("hostile HTTP: the connection limit answers 503 and frees up again") {
  auto p = test::loopback_params("hostile_limit");
  p.max_connections = 4;
  Server server(p);
  server.start();
  const int port = server.port();
  // Four keep-alive connections that each made a request and stay open.
  std::vector<int> held;
  for (int i = 0; i < 4; ++i) {
    int fd = test::connect_loopback(port);
    test::send_all(fd, "GET /api/v1/tracks HTTP/1.1\r\nHost: x\r\n\r\n");
    char buf[4096];
    CHECK(::recv(fd, buf, sizeof buf, 0) > 0);
    held.push_back(fd);
  }
  auto refused = http_get(port, "/api/v1/tracks");
  CHECK(refused.status == 503);
  CHECK(test::json_of(refused)["error"] == "too_many_connections");
  for (int fd : held) ::close(fd);
  CHECK(test::eventually([&] { return healthy(port); }, 3000));
}
