// Bounded memory against any client (issue #24 rows 1, 4 and 9): a client that does not read is
// dropped once its queue is over its bound, idle connections neither count against the
// connection limit nor stay open, and running out of file descriptors neither spins nor floods
// the log. Real sockets to a real server on 127.0.0.1; memory is this process's RSS.
#include "server_fixture.hpp"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>

using namespace actiond;
using namespace actiond::service;
using actiond::test::eventually;
using actiond::test::http_get;

// AddressSanitizer keeps freed blocks in a quarantine (256 MB by default), which the RSS bounds
// below would count as growth; a small quarantine keeps its use-after-free checks and lets RSS
// measure the server. (Release: the pipelined flood grows RSS by 0 MB; ASan, default: 304 MB.)
extern "C" const char* __asan_default_options() { return "quarantine_size_mb=8"; }

namespace {

long rss_kb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  return 0;
}

std::string masked_ping() {
  std::string f;
  f.push_back(char(0x89));
  f.push_back(char(0x80 | 125));
  const char key[4] = {0x11, 0x22, 0x33, 0x44};
  f.append(key, 4);
  for (int i = 0; i < 125; ++i) f.push_back(char('p' ^ key[i & 3]));
  return f;
}

}  // namespace

TEST_CASE("bounds: a WebSocket client that pings and never reads is dropped with 1008, memory stays bounded") {
  auto p = test::loopback_params("bounds_ping_flood");
  p.ws_send_buffer_bytes = 65536;
  Server server(p);
  server.start();
  test::WsClient ws(server.port(), "/api/v1/stream", "", /*rcvbuf=*/4096);
  REQUIRE(ws.handshake.status == 101);
  timeval tv{1, 0};
  setsockopt(ws.fd(), SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  std::string batch;
  for (int i = 0; i < 256; ++i) batch += masked_ping();
  const long rss0 = rss_kb();
  long grown = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(6);
  while (std::chrono::steady_clock::now() < end && server.counters().ws_slow_disconnects == 0) {
    if (!test::send_all(ws.fd(), batch)) break;  // the server stopped reading us
    grown = std::max(grown, rss_kb() - rss0);
    if (grown > 300 * 1024) break;  // unbounded: stop before the machine suffers
  }
  CHECK(test::eventually([&] { return server.counters().ws_slow_disconnects == 1; }, 4000));
  MESSAGE("RSS grew by " << grown / 1024 << " MB under the ping flood");
  CHECK(grown < 64 * 1024);
  // What was queued before the bound, then the close frame: 1008 (policy: it does not read).
  std::optional<uint16_t> code;
  for (int i = 0; i < 100000 && !code; ++i) {
    auto f = ws.read_frame(3000);
    if (!f) break;
    if (f->opcode == 0x8 && f->payload.size() >= 2) code = uint16_t((uint8_t(f->payload[0]) << 8) | uint8_t(f->payload[1]));
  }
  CHECK(code == std::optional<uint16_t>(ws_policy));
  auto m = http_get(server.port(), "/metrics");
  CHECK(m.body.find("actiond_websocket_slow_disconnects_total 1\n") != std::string::npos);
  CHECK(http_get(server.port(), "/api/v1/tracks").status == 200);
}

TEST_CASE("bounds: pipelined requests from a client that never reads do not grow the server") {
  auto p = test::loopback_params("bounds_pipeline");
  Server server(p);
  server.start();
  int fd = test::connect_loopback(server.port(), /*rcvbuf=*/4096);
  timeval tv{1, 0};
  setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  std::string batch;
  for (int i = 0; i < 500; ++i) batch += "GET /api/v1/events?limit=1000 HTTP/1.1\r\nHost: x\r\n\r\n";
  const long rss0 = rss_kb();
  long grown = 0;
  size_t sent = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(4);
  while (std::chrono::steady_clock::now() < end) {
    if (!test::send_all(fd, batch)) break;
    sent += batch.size();
    grown = std::max(grown, rss_kb() - rss0);
    if (grown > 300 * 1024) break;
  }
  MESSAGE("sent " << sent / 1024 << " kB of pipelined requests; RSS grew by " << grown / 1024 << " MB");
  CHECK(grown < 64 * 1024);
  CHECK(http_get(server.port(), "/api/v1/tracks").status == 200);  // others are served
  ::close(fd);
}

TEST_CASE("bounds: idle connections that never send a byte do not count against max_connections") {
  auto p = test::loopback_params("bounds_idle");
  p.max_connections = 32;
  Server server(p);
  server.start();
  std::vector<int> idle;
  for (int i = 0; i < 200; ++i) idle.push_back(test::connect_loopback(server.port()));
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // the sweep has seen them all
  // A real client is served at once, not answered 503 until the idle ones time out.
  const auto t0 = std::chrono::steady_clock::now();
  auto r = http_get(server.port(), "/api/v1/tracks");
  CHECK(r.status == 200);
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(2));
  for (int fd : idle) ::close(fd);
}

TEST_CASE("bounds: an idle connection is closed after the header timeout, shorter than the request timeout") {
  auto p = test::loopback_params("bounds_header_timeout");
  p.request_timeout_s = 30;
  p.header_timeout_s = 1;
  Server server(p);
  server.start();
  int idle = test::connect_loopback(server.port());
  const auto t0 = std::chrono::steady_clock::now();
  CHECK(test::closed_by_peer(idle, 5000));
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(4));
  ::close(idle);
  // A keep-alive connection that made a request may stay idle up to request_timeout_s.
  int kept = test::connect_loopback(server.port());
  test::send_all(kept, "GET /api/v1/tracks HTTP/1.1\r\nHost: x\r\n\r\n");
  char buf[4096];
  CHECK(::recv(kept, buf, sizeof buf, 0) > 0);
  CHECK_FALSE(test::closed_by_peer(kept, 2500));
  ::close(kept);
}

namespace {
double cpu_seconds_of(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const size_t close = s.rfind(')');
  if (close == std::string::npos) return 0;
  std::istringstream in(s.substr(close + 2));
  std::string field;
  double utime = 0, stime = 0;
  for (int i = 3; i <= 15 && in >> field; ++i) {
    if (i == 14) utime = std::atof(field.c_str());
    if (i == 15) stime = std::atof(field.c_str());
  }
  return (utime + stime) / double(sysconf(_SC_CLK_TCK));
}
}  // namespace

TEST_CASE("bounds: out of file descriptors, accepting pauses: no spin, a rate-limited log, a metric") {
  auto p = test::loopback_params("bounds_emfile");
  p.header_timeout_s = 30;  // the idle connections stay while we measure
  p.request_timeout_s = 30;
  const std::string log_path = (test::scratch_dir("bounds_emfile") / "stderr.log").string();
  int pipefd[2];
  REQUIRE(::pipe(pipefd) == 0);
  pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    ::close(pipefd[0]);
    int logfd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(logfd, 2);
    try {
      Server server(p);
      server.start();
      rlimit lim{64, 64};
      ::setrlimit(RLIMIT_NOFILE, &lim);
      int port = server.port();
      if (::write(pipefd[1], &port, sizeof port) != sizeof port) ::_exit(1);
      std::this_thread::sleep_for(std::chrono::seconds(60));  // killed long before
    } catch (...) {
    }
    ::_exit(0);
  }
  ::close(pipefd[1]);
  int port = 0;
  REQUIRE(::read(pipefd[0], &port, sizeof port) == sizeof port);
  ::close(pipefd[0]);
  std::vector<int> idle;
  for (int i = 0; i < 120; ++i) idle.push_back(test::connect_loopback(port));  // the backlog takes the rest
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const double cpu0 = cpu_seconds_of(child);
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const double cpu = cpu_seconds_of(child) - cpu0;
  MESSAGE("server CPU over 2 s out of descriptors: " << cpu << " s");
  CHECK(cpu < 0.5);
  for (int fd : idle) ::close(fd);
  // Accepting resumes once descriptors are free again.
  CHECK(eventually([&] { return http_get(port, "/api/v1/tracks").status == 200; }, 8000));
  auto m = http_get(port, "/metrics");
  CHECK(m.body.find("actiond_accept_errors_total 0\n") == std::string::npos);
  CHECK(m.body.find("actiond_accept_errors_total") != std::string::npos);
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  std::ifstream logf(log_path);
  size_t lines = 0;
  for (std::string line; std::getline(logf, line);) ++lines;
  MESSAGE("stderr lines: " << lines);
  CHECK(lines < 50);
}
