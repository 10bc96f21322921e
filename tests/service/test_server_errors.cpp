// Every error answer is JSON ({"error": CODE, "message": TEXT}) with the right status, also those
// that libevent's evhttp would answer itself with an HTML page before our handler runs (a
// malformed request line, heads and bodies over the limits, methods it does not know, a bad
// Expect). Raw TCP sockets to a real server on 127.0.0.1.
#include "actiond/service/http_api.hpp"
#include "server_fixture.hpp"

using namespace actiond;
using namespace actiond::service;
using actiond::test::raw_request;

namespace {

// `r` is a JSON error answer with `status` and error code `code`.
std::string header(const test::HttpReply& r, const std::string& name) {
  auto it = r.headers.find(name);
  return it == r.headers.end() ? "" : it->second;
}

void check_json_error(const test::HttpReply& r, int status, const std::string& code) {
  INFO("answer: " << r.raw.substr(0, 400));
  CHECK(r.status == status);
  CHECK(header(r, "content-type") == "application/json");
  const auto j = test::json_of(r);
  REQUIRE(j.is_object());
  CHECK(j["error"] == code);
  CHECK(j["message"].is_string());
  CHECK(r.raw.find("<HTML>") == std::string::npos);
}

const std::string kHead = "Host: x\r\nConnection: close\r\n";

}  // namespace

TEST_CASE("http errors: requests evhttp cannot parse get JSON 400s") {
  auto p = test::loopback_params("errors_parse");
  Server server(p);
  server.start();
  const int port = server.port();
  std::string binary;
  for (int i = 0; i < 2000; ++i) binary.push_back(char((i * 7919) & 0xFF));
  const std::vector<std::string> bad = {
      "GARBAGE\r\n\r\n",
      "GET\r\n\r\n",
      "GET /api/v1/tracks HTTP/1.1\r\nBad Header Line\r\n\r\n",
      "GET /api/v1/tracks HTTP/1.1\r\nHost: x\r\nContent-Length: -5\r\n\r\n",
      "GET /api/v1/tracks HTTP/1.1\r\nHost: x\r\nContent-Length: 12abc\r\n\r\n",
      binary + "\r\n\r\n",
  };
  for (const auto& bytes : bad) {
    CAPTURE(bytes.substr(0, 60));
    check_json_error(raw_request(port, bytes, 3000), 400, "bad_request");
  }
  check_json_error(raw_request(port, "GET / HTTP/9.9\r\n\r\n"), 505, "http_version_not_supported");
  check_json_error(raw_request(port, "GET /api/v1/tracks HTTP/1.1\r\nX-Actiond-Guard: 1\r\n\r\n"), 400,
                   "bad_request");
  CHECK(test::http_get(port, "/api/v1/tracks").status == 200);  // still serving
}

TEST_CASE("http errors: methods evhttp does not know get the API's JSON 405") {
  auto p = test::loopback_params("errors_method");
  Server server(p);
  server.start();
  for (const char* method : {"TRACE", "CONNECT", "BREW", "PROPFIND"}) {
    CAPTURE(std::string(method));
    auto r =
        raw_request(server.port(), std::string(method) + " /api/v1/tracks HTTP/1.1\r\n" + kHead + "\r\n");
    check_json_error(r, 405, "method_not_allowed");
    CHECK(header(r, "allow") == "GET, HEAD, OPTIONS");
  }
}

TEST_CASE("http errors: a request target over max_uri_bytes is a JSON 414, however long") {
  auto p = test::loopback_params("errors_uri");
  p.max_uri_bytes = 256;
  p.max_header_bytes = 4096;
  Server server(p);
  server.start();
  const int port = server.port();
  // Just over our limit, and far over evhttp's own limit on the request line.
  for (size_t n : {300, 5000, 100000}) {
    CAPTURE(n);
    auto r = raw_request(port, "GET /api/v1/" + std::string(n, 'a') + " HTTP/1.1\r\n" + kHead + "\r\n");
    check_json_error(r, 414, "uri_too_long");
  }
  CHECK(test::http_get(port, "/api/v1/tracks?" + std::string(200, 'x')).status == 400);  // under: routed
}

TEST_CASE("http errors: request headers over max_header_bytes are a JSON 431, however large") {
  auto p = test::loopback_params("errors_headers");
  p.max_header_bytes = 4096;
  Server server(p);
  server.start();
  const int port = server.port();
  for (size_t n : {5000, 20000, 200000}) {
    CAPTURE(n);
    auto r = raw_request(
        port, "GET /api/v1/tracks HTTP/1.1\r\n" + kHead + "X-Big: " + std::string(n, 'a') + "\r\n\r\n");
    check_json_error(r, 431, "headers_too_large");
  }
  std::string many = "GET /api/v1/tracks HTTP/1.1\r\n" + kHead;
  for (int i = 0; i < 2000; ++i) many += "X-" + std::to_string(i) + ": v\r\n";
  check_json_error(raw_request(port, many + "\r\n"), 431, "headers_too_large");
  // Just under the limit is served.
  auto ok = raw_request(
      port, "GET /api/v1/tracks HTTP/1.1\r\n" + kHead + "X-Big: " + std::string(3500, 'a') + "\r\n\r\n");
  CHECK(ok.status == 200);
}

TEST_CASE("http errors: a body over max_body_bytes is a JSON 413; a chunked body a JSON 411") {
  auto p = test::loopback_params("errors_body");
  p.max_body_bytes = 1024;
  Server server(p);
  server.start();
  const int port = server.port();
  for (size_t n : {2000, 50000, 10000000}) {
    CAPTURE(n);
    // The length is declared, only part of the body is sent: the answer must not wait for it.
    auto r = raw_request(port, "POST /api/v1/tracks HTTP/1.1\r\n" + kHead +
                                   "Content-Length: " + std::to_string(n) + "\r\n\r\n" +
                                   std::string(std::min<size_t>(n, 1500), 'b'));
    check_json_error(r, 413, "body_too_large");
  }
  auto chunked = raw_request(port, "POST /api/v1/tracks HTTP/1.1\r\n" + kHead +
                                       "Transfer-Encoding: chunked\r\n\r\n800\r\n" + std::string(0x800, 'c') +
                                       "\r\n0\r\n\r\n");
  check_json_error(chunked, 411, "length_required");  // the API takes no bodies: Content-Length only
  // Expect: 100-continue with a body over the limit is refused before the body is sent.
  auto expect = raw_request(port, "POST /api/v1/tracks HTTP/1.1\r\n" + kHead +
                                      "Expect: 100-continue\r\nContent-Length: 5000\r\n\r\n");
  check_json_error(expect, 413, "body_too_large");
  // A small body is read and the request routed as usual (the API is read-only).
  auto small =
      raw_request(port, "POST /api/v1/tracks HTTP/1.1\r\n" + kHead + "Content-Length: 10\r\n\r\n0123456789");
  check_json_error(small, 405, "method_not_allowed");
}

TEST_CASE("http errors: an Expect other than 100-continue is a JSON 417") {
  auto p = test::loopback_params("errors_expect");
  Server server(p);
  server.start();
  auto r = raw_request(server.port(), "GET /api/v1/tracks HTTP/1.1\r\n" + kHead + "Expect: teapot\r\n\r\n");
  check_json_error(r, 417, "expectation_failed");
}

TEST_CASE("http errors: keep-alive requests before a bad one are answered first, in order") {
  auto p = test::loopback_params("errors_pipeline");
  p.max_header_bytes = 2048;
  Server server(p);
  server.start();
  auto r = raw_request(server.port(),
                       "GET /api/v1/tracks HTTP/1.1\r\nHost: x\r\n\r\n"
                       "GET /api/v1/tracks HTTP/1.1\r\nHost: x\r\nX-Big: " +
                           std::string(5000, 'a') + "\r\n\r\n");
  CHECK(r.status == 200);
  const size_t second = r.raw.find("HTTP/1.1 431");
  CHECK(second != std::string::npos);
  if (second != std::string::npos)
    check_json_error(test::parse_reply(r.raw.substr(second)), 431, "headers_too_large");
}

TEST_CASE("http heads: what check_request_head takes and what it refuses") {
  const HeadLimits lim{256, 64, 100};
  auto status = [&](const std::string& head) { return check_request_head(head, lim).status; };
  CHECK(status("GET /api/v1/tracks HTTP/1.1\r\nHost: x\r\n\r\n") == 0);
  CHECK(status("GET / HTTP/1.0\n\n") == 0);  // bare LF line ends, as evhttp takes them
  const HeadVerdict post = check_request_head("POST / HTTP/1.1\r\nHost: x\r\ncontent-length:  42 \r\n\r\n", lim);
  CHECK(post.status == 0);
  CHECK(post.body_bytes == 42);
  CHECK(check_request_head("GET /s HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\n\r\n", lim).upgrade);
  CHECK(status("GET / HTTP/1.1\r\n\r\n") == 400);                // HTTP/1.1 needs a Host (RFC 9112 3.2)
  CHECK(status("GET / HTTP/1.1\r\nHost: a\r\nhost: b\r\n\r\n") == 400);  // ... exactly one
  CHECK(status("GET  / HTTP/1.1\r\n\r\n") == 400);               // two spaces
  CHECK(status("GET / HTTP/1.1 x\r\n\r\n") == 400);              // a third word
  CHECK(status("G@T / HTTP/1.1\r\n\r\n") == 400);                // not a token
  CHECK(status("GET /\x01 HTTP/1.1\r\n\r\n") == 400);            // control character in the target
  CHECK(status("GET / HTTP/1.1\r\nX: a\x01\r\n\r\n") == 400);    // ... in a value
  CHECK(status("GET / HTTP/1.1\r\nX: a\r\n b\r\n\r\n") == 400);  // folded line
  CHECK(status("GET / HTTP/1.1\r\nNoColon\r\n\r\n") == 400);
  CHECK(status("GET / HTTP/1.1\r\nContent-Length: 1\r\nContent-Length: 2\r\n\r\n") == 400);
  CHECK(status("GET / HTTP/2.0\r\n\r\n") == 505);
  CHECK(status("GET /" + std::string(64, 'a') + " HTTP/1.1\r\n\r\n") == 414);
  CHECK(status("GET / HTTP/1.1\r\nX: " + std::string(260, 'a') + "\r\n\r\n") == 431);
  CHECK(status("POST / HTTP/1.1\r\nContent-Length: 101\r\n\r\n") == 413);
  CHECK(status("POST / HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n") == 411);
  CHECK(status("GET / HTTP/1.1\r\nExpect: 200-ok\r\n\r\n") == 417);
  // Partial heads: refused as soon as the refusal is certain, else not yet.
  CHECK(check_partial_head("GET /api/v1/tr", lim).status == 0);
  CHECK(check_partial_head("GET / HTTP/1.1\r\nHost: x", lim).status == 0);
  CHECK(check_partial_head("GET / HTTP/1.1\r", lim).status == 0);  // the LF comes next
  CHECK(check_partial_head("\x16\x03\x01\x02", lim).status == 400);  // a TLS hello
  CHECK(check_partial_head("GET /" + std::string(70, 'a'), lim).status == 414);
  CHECK(check_partial_head("GET / HTTP/1.1\r\nX: " + std::string(300, 'a'), lim).status == 431);
}

TEST_CASE("http errors: a valid head that arrives in pieces is served, an upgrade refused keeps HTTP") {
  auto p = test::loopback_params("errors_pieces");
  Server server(p);
  server.start();
  int fd = test::connect_loopback(server.port());
  for (const char* piece :
       {"GE", "T /api/v1/tra", "cks HTTP/1.1\r", "\nHost: x\r\nConnection: cl", "ose\r\n", "\r\n"}) {
    REQUIRE(test::send_all(fd, piece));
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
  }
  auto r = test::parse_reply(test::read_all(fd, 3000));
  ::close(fd);
  CHECK(r.status == 200);
  // An Upgrade that is not a WebSocket handshake is answered, and the next request on the
  // connection is checked and served as usual.
  auto two = raw_request(server.port(),
                         "GET /api/v1/tracks HTTP/1.1\r\nHost: x\r\nUpgrade: h2c\r\n\r\n"
                         "GET /api/v1/health HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  CHECK(two.status == 200);
  CHECK(two.raw.find("HTTP/1.1 503") != std::string::npos);  // /health: no camera in this test
}
