#pragma once
// Raw loopback TCP clients for the service tests: HTTP/1.1 requests, a WebSocket client that
// frames by hand (so tests can also send what a real client never would), and a tiny webhook
// receiver. Blocking sockets with timeouts, 127.0.0.1 only.
#include "actiond/service/crypto.hpp"
#include "actiond/service/websocket_frame.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace actiond::test {

inline int connect_loopback(int port, int rcvbuf = 0) {
  int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (rcvbuf > 0) setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
  timeval tv{5, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(uint16_t(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    throw std::runtime_error(std::string("connect: ") + std::strerror(errno));
  }
  return fd;
}

inline bool send_all(int fd, const std::string& s) {
  size_t off = 0;
  while (off < s.size()) {
    ssize_t n = ::send(fd, s.data() + off, s.size() - off, MSG_NOSIGNAL);
    if (n <= 0) return false;
    off += size_t(n);
  }
  return true;
}

// Reads until the peer closes (or the timeout); returns what arrived.
inline std::string read_all(int fd, int timeout_ms = 5000) {
  std::string out;
  char buf[65536];
  auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < end) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    out.append(buf, size_t(n));
  }
  return out;
}

// True when the peer closed the connection within the timeout.
inline bool closed_by_peer(int fd, int timeout_ms) {
  char buf[4096];
  auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < end) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    ssize_t n = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK)) return true;
  }
  return false;
}

struct HttpReply {
  int status = 0;
  std::map<std::string, std::string> headers;  // lower-case names
  std::string body;
  std::string raw;
};

inline HttpReply parse_reply(const std::string& raw) {
  HttpReply r;
  r.raw = raw;
  size_t end = raw.find("\r\n\r\n");
  if (raw.size() < 12 || end == std::string::npos) return r;
  r.status = std::atoi(raw.c_str() + 9);
  size_t pos = raw.find("\r\n") + 2;
  while (pos < end) {
    size_t eol = raw.find("\r\n", pos);
    std::string line = raw.substr(pos, eol - pos);
    size_t colon = line.find(':');
    if (colon != std::string::npos) {
      std::string k = line.substr(0, colon);
      for (auto& c : k) c = char(std::tolower(static_cast<unsigned char>(c)));
      std::string v = line.substr(colon + 1);
      v.erase(0, v.find_first_not_of(' '));
      r.headers[k] = v;
    }
    pos = eol + 2;
  }
  r.body = raw.substr(end + 4);
  return r;
}

// Sends raw bytes, reads the whole answer (the server closes: we ask it to).
inline HttpReply raw_request(int port, const std::string& bytes, int timeout_ms = 5000) {
  int fd = connect_loopback(port);
  send_all(fd, bytes);
  std::string raw = read_all(fd, timeout_ms);
  ::close(fd);
  return parse_reply(raw);
}

inline HttpReply http_get(int port, const std::string& target, const std::string& extra_headers = "",
                          const std::string& method = "GET") {
  return raw_request(port, method + " " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n" +
                               extra_headers + "\r\n");
}

// A WebSocket client speaking RFC 6455 by hand.
class WsClient {
 public:
  explicit WsClient(int port, const std::string& target = "/api/v1/stream", const std::string& extra = "",
                    int rcvbuf = 0)
      : fd_(connect_loopback(port, rcvbuf)) {
    send_all(fd_, "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                  "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n" + extra + "\r\n");
    // Read the handshake response byte by byte up to the blank line (frames may follow).
    std::string head;
    char c;
    while (head.size() < 8192 && ::recv(fd_, &c, 1, 0) == 1) {
      head += c;
      if (head.size() >= 4 && head.compare(head.size() - 4, 4, "\r\n\r\n") == 0) break;
    }
    handshake = parse_reply(head);
  }
  ~WsClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  WsClient(const WsClient&) = delete;
  WsClient& operator=(const WsClient&) = delete;
  int fd() const { return fd_; }

  HttpReply handshake;

  // A client frame: masked unless told otherwise.
  bool send_frame(uint8_t first_byte, const std::string& payload, bool masked = true) {
    std::string f;
    f.push_back(char(first_byte));
    const uint8_t m = masked ? 0x80 : 0;
    if (payload.size() < 126) f.push_back(char(m | payload.size()));
    else if (payload.size() <= 0xFFFF) {
      f.push_back(char(m | 126));
      f.push_back(char(payload.size() >> 8)), f.push_back(char(payload.size() & 0xFF));
    } else {
      f.push_back(char(m | 127));
      for (int i = 7; i >= 0; --i) f.push_back(char((uint64_t(payload.size()) >> (8 * i)) & 0xFF));
    }
    const uint8_t key[4] = {0x37, 0xfa, 0x21, 0x3d};
    if (masked) f.append(reinterpret_cast<const char*>(key), 4);
    for (size_t i = 0; i < payload.size(); ++i) f.push_back(masked ? char(payload[i] ^ key[i & 3]) : payload[i]);
    return send_all(fd_, f);
  }

  struct Frame {
    uint8_t opcode = 0;
    bool fin = false;
    std::string payload;
  };
  // Next server frame, or nullopt on timeout / close of the socket.
  std::optional<Frame> read_frame(int timeout_ms = 3000) {
    auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      if (buf_.size() >= 2) {
        const uint8_t* p = reinterpret_cast<const uint8_t*>(buf_.data());
        uint64_t len = p[1] & 0x7F;
        size_t h = 2;
        if (len == 126 && buf_.size() >= 4) len = (uint64_t(p[2]) << 8) | p[3], h = 4;
        else if (len == 127 && buf_.size() >= 10) {
          len = 0;
          for (int i = 0; i < 8; ++i) len = (len << 8) | p[2 + i];
          h = 10;
        }
        if (!((p[1] & 0x7F) >= 126 && h == 2) && buf_.size() >= h + len) {
          Frame f{uint8_t(p[0] & 0x0F), bool(p[0] & 0x80), buf_.substr(h, size_t(len))};
          buf_.erase(0, h + size_t(len));
          return f;
        }
      }
      auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now()).count();
      if (left <= 0) return std::nullopt;
      pollfd pf{fd_, POLLIN, 0};
      if (::poll(&pf, 1, int(left)) <= 0) return std::nullopt;
      char tmp[65536];
      ssize_t n = ::recv(fd_, tmp, sizeof tmp, 0);
      if (n <= 0) return std::nullopt;
      buf_.append(tmp, size_t(n));
    }
  }
  // Next text message (skipping pings), or nullopt.
  std::optional<std::string> read_text(int timeout_ms = 3000) {
    for (;;) {
      auto f = read_frame(timeout_ms);
      if (!f) return std::nullopt;
      if (f->opcode == 0x1) return f->payload;
      if (f->opcode == 0x8) return std::nullopt;
    }
  }

 private:
  int fd_;
  std::string buf_;
};

// A webhook receiver on 127.0.0.1 (ephemeral port): answers each POST with `status()`, records
// the requests. One connection at a time, which is how the dispatcher delivers.
class WebhookReceiver {
 public:
  struct Request {
    std::string target;
    std::map<std::string, std::string> headers;  // lower-case
    std::string body;
    std::chrono::steady_clock::time_point when;  // when it arrived
  };

  // `port` 0 = ephemeral; a given port lets a receiver come back on the same URL. `headers`: extra
  // response header lines (each ending in CRLF) for the index-th request.
  explicit WebhookReceiver(std::function<int(size_t)> status = [](size_t) { return 200; }, int port = 0,
                           std::function<std::string(size_t)> headers = {})
      : status_(std::move(status)), headers_(std::move(headers)), fixed_port_(port) {
    listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    int one = 1;
    setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(uint16_t(fixed_port_));
    if (::bind(listen_fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) throw std::runtime_error("bind");
    ::listen(listen_fd_, 16);
    socklen_t len = sizeof a;
    getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { run(); });
  }
  ~WebhookReceiver() { shutdown(); }
  void shutdown() {
    if (stop_.exchange(true)) return;
    ::shutdown(listen_fd_, SHUT_RDWR);
    if (thread_.joinable()) thread_.join();
    ::close(listen_fd_);
  }
  int port() const { return port_; }
  std::vector<Request> requests() const {
    std::lock_guard l(mu_);
    return requests_;
  }
  size_t count() const {
    std::lock_guard l(mu_);
    return requests_.size();
  }
  bool wait_for(size_t n, int timeout_ms) const {
    auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (std::chrono::steady_clock::now() < end) {
      if (count() >= n) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return count() >= n;
  }

 private:
  void run() {
    while (!stop_) {
      pollfd p{listen_fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      int c = ::accept(listen_fd_, nullptr, nullptr);
      if (c < 0) continue;
      timeval tv{3, 0};
      setsockopt(c, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
      std::string data;
      char buf[8192];
      size_t head_end = std::string::npos, need = 0;
      while (true) {
        ssize_t n = ::recv(c, buf, sizeof buf, 0);
        if (n <= 0) break;
        data.append(buf, size_t(n));
        if (head_end == std::string::npos && (head_end = data.find("\r\n\r\n")) != std::string::npos) {
          auto r = parse_reply("HTTP/1.1 000 X\r\n" + data.substr(data.find("\r\n") + 2));
          need = head_end + 4 + size_t(std::atoi(r.headers["content-length"].c_str()));
        }
        if (head_end != std::string::npos && data.size() >= need) break;
      }
      if (head_end != std::string::npos) {
        HttpReply parsed = parse_reply("HTTP/1.1 000 X\r\n" + data.substr(data.find("\r\n") + 2));
        Request r;
        size_t sp1 = data.find(' '), sp2 = data.find(' ', sp1 + 1);
        r.target = data.substr(sp1 + 1, sp2 - sp1 - 1);
        r.headers = parsed.headers;
        r.body = parsed.body;
        r.when = std::chrono::steady_clock::now();
        size_t index;
        {
          std::lock_guard l(mu_);
          index = requests_.size();
          requests_.push_back(r);
        }
        int code = status_(index);
        send_all(c, "HTTP/1.1 " + std::to_string(code) + " X\r\nContent-Length: 2\r\nConnection: close\r\n" +
                        (headers_ ? headers_(index) : std::string()) + "\r\nok");
      }
      ::close(c);
    }
  }
  std::function<int(size_t)> status_;
  std::function<std::string(size_t)> headers_;
  int fixed_port_ = 0;
  int listen_fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  mutable std::mutex mu_;
  std::vector<Request> requests_;
};

}  // namespace actiond::test
