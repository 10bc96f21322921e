#pragma once
// Talking to a real daemon from a bench (soak, service, fleet): starting it with its output on
// pipes, reading its log for the API port, loopback connections, one-shot GETs and samples of
// its Prometheus page.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace actiond::bench {

// Starts argv (argv[0] a path) with its stdout and stderr on pipes; returns the child's pid and
// the read ends in out_fd and err_fd.
inline pid_t spawn_piped(const std::vector<std::string>& argv, int& out_fd, int& err_fd) {
  int out_pipe[2], err_pipe[2];
  if (::pipe(out_pipe) != 0 || ::pipe(err_pipe) != 0) throw std::runtime_error("pipe");
  const pid_t child = ::fork();
  if (child < 0) throw std::runtime_error("fork");
  if (child == 0) {
    ::dup2(out_pipe[1], 1);
    ::dup2(err_pipe[1], 2);
    for (int fd : {out_pipe[0], out_pipe[1], err_pipe[0], err_pipe[1]}) ::close(fd);
    std::vector<char*> a;
    for (auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    ::execv(a[0], a.data());
    ::_exit(127);
  }
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  out_fd = out_pipe[0], err_fd = err_pipe[0];
  return child;
}

// Reads a daemon's stderr until it closes: the API port from its "serving on ... (port N"
// line and the last 4 KiB of the log, written under out.mu (out has mu, port and log_tail).
template <class Out>
void read_daemon_stderr(int fd, Out& out) {
  std::string buf;
  char tmp[8192];
  for (ssize_t n; (n = ::read(fd, tmp, sizeof tmp)) > 0;) {
    buf.append(tmp, size_t(n));
    std::lock_guard l(out.mu);
    if (!out.port) {
      const size_t at = buf.find("serving on ");
      const size_t p = at == std::string::npos ? at : buf.find("(port ", at);
      if (p != std::string::npos) out.port = std::atoi(buf.c_str() + p + 6);
    }
    out.log_tail = buf.substr(buf.size() > 4096 ? buf.size() - 4096 : 0);
    if (buf.size() > 65536) buf.erase(0, buf.size() - 8192);
  }
  ::close(fd);
}

// The API port read_daemon_stderr() found, polled every 50 ms for at most `seconds`; 0 when the
// daemon did not start serving by then.
template <class Out>
int wait_for_port(Out& out, double seconds) {
  for (int i = 0; i < int(seconds * 20); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::lock_guard l(out.mu);
    if (out.port) return out.port;
  }
  return 0;
}

// A TCP connection to 127.0.0.1:port with 5 s send and receive timeouts, and a receive buffer
// of rcvbuf bytes when rcvbuf > 0 (set before connecting, so the window is small from the
// start: a client that reads slowly); -1 when it is refused.
inline int loopback_connect(int port, int rcvbuf = 0) {
  int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (rcvbuf > 0) ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
  timeval tv{5, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(uint16_t(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// Sends all of s (false when the peer is gone or the send timed out).
inline bool send_all(int fd, const std::string& s) {
  for (size_t off = 0; off < s.size();) {
    const ssize_t n = ::send(fd, s.data() + off, s.size() - off, MSG_NOSIGNAL);
    if (n <= 0) return false;
    off += size_t(n);
  }
  return true;
}

// GET on a fresh loopback connection: the status and the body ({0, ""} when it failed).
inline std::pair<int, std::string> http_get(int port, const std::string& target) {
  const int fd = loopback_connect(port);
  if (fd < 0) return {0, ""};
  send_all(fd, "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
  std::string raw;
  char buf[65536];
  for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) raw.append(buf, size_t(n));
  ::close(fd);
  const size_t end = raw.find("\r\n\r\n");
  if (raw.size() < 12 || end == std::string::npos) return {0, ""};
  return {std::atoi(raw.c_str() + 9), raw.substr(end + 4)};
}

// The value of a sample in a Prometheus text page, -1 if absent. The daemon puts its camera's
// name first on every sample ({name="...",...}); `name` is given without it: unlabelled
// ("actiond_frames_total") or with its other labels ("x{stage=\"total\"}").
inline double prometheus_sample(const std::string& page_in, const std::string& name) {
  std::string page;
  page.reserve(page_in.size());
  for (size_t i = 0; i < page_in.size();) {
    if (page_in.compare(i, 7, "{name=\"") == 0) {
      const size_t close = page_in.find('"', i + 7);
      if (close == std::string::npos) break;
      i = close + 1;
      if (i < page_in.size() && page_in[i] == ',') ++i;
      if (i < page_in.size() && page_in[i] == '}') ++i;
      else page += '{';
      continue;
    }
    page += page_in[i++];
  }
  for (size_t pos = 0; (pos = page.find(name + " ", pos)) != std::string::npos; pos += name.size())
    if (pos == 0 || page[pos - 1] == '\n') return std::atof(page.c_str() + pos + name.size() + 1);
  return -1;
}

}  // namespace actiond::bench
