// actiond-bench soak: the real daemon for a long run on a live synthetic camera, with faults.
//
//   actiond-bench soak [--minutes 60] [--people 3] [--sample-s 30] [--json FILE]
//     runs `actiond` from this program's folder on `synth:people=N,size=320x240,...` with a stall (8 s every
//     10 min) and an unplug (6 s every 10 min) of the camera, a store limited to 0.25 MB (it fills,
//     commits fail as on a full disk, retention frees room), and from this process:
//       - a WebSocket client that reads everything (answers pings): the reference for loss;
//       - a client that never reads (reconnected whenever it is dropped);
//       - every 5 minutes a client that floods pings for 20 s and never reads;
//       - a webhook receiver that flaps: 60 s up (200), 20 s down (refused), 20 s 503 Retry-After: 2;
//       - /api/v1/health every 2 s (the states it went through).
//     Reports the daemon's RSS over time, dropped frames, events lost (published but never on the
//     stream, refused at publish, or never delivered to the webhook) and duplicates.
#include "bench/bench_daemon.hpp"
#include "bench/bench_util.hpp"
#include "common/subcommands.hpp"

#include <nlohmann/json.hpp>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace {

using namespace actiond::bench;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

struct Options {
  double minutes = 60;
  int people = 3;
  double sample_s = 30;
  std::string json_path;
};

std::string client_frame(uint8_t first, const std::string& payload) {
  std::string f;
  f.push_back(char(first));
  if (payload.size() < 126) {
    f.push_back(char(0x80 | payload.size()));
  } else {
    f.push_back(char(0x80 | 126));
    f.push_back(char(payload.size() >> 8)), f.push_back(char(payload.size() & 0xFF));
  }
  const char key[4] = {0x5a, 0x13, 0x77, 0x21};
  f.append(key, 4);
  for (size_t i = 0; i < payload.size(); ++i) f.push_back(char(payload[i] ^ key[i & 3]));
  return f;
}

// Opens /api/v1/stream: the socket after the 101, or -1.
int open_stream(int port, int rcvbuf = 0) {
  int fd = loopback_connect(port, rcvbuf);
  if (fd < 0) return -1;
  send_all(fd,
           "GET /api/v1/stream HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
           "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n");
  std::string head;
  char c;
  while (head.size() < 8192 && ::recv(fd, &c, 1, 0) == 1) {
    head += c;
    if (head.size() >= 4 && head.compare(head.size() - 4, 4, "\r\n\r\n") == 0) break;
  }
  if (head.rfind("HTTP/1.1 101", 0) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

struct Shared {
  std::mutex mu;
  std::set<uint64_t> published;  // ids on the daemon's stdout
  uint64_t refused = 0;          // events printed with id 0 (publish() refused them)
  std::set<uint64_t> streamed;   // ids the reading client got
  uint64_t stream_duplicates = 0;
  std::set<uint64_t> hooked;  // ids the webhook receiver acknowledged
  uint64_t hook_duplicates = 0;
  uint64_t hook_requests = 0;
  std::map<std::string, uint64_t> health_states;  // "status/camera" -> times seen
  std::map<std::string, uint64_t> problems;       // problem text prefix -> times seen
  int reader_reconnects = 0;
  int stalled_drops = 0;
  int floods = 0, floods_dropped = 0;
  long flood_peak_rss_kb = 0;
  int port = 0;
  std::string log_tail;
};

void read_daemon_stdout(int fd, Shared& sh) {
  std::string buf;
  char tmp[65536];
  for (ssize_t n; (n = ::read(fd, tmp, sizeof tmp)) > 0;) {
    buf.append(tmp, size_t(n));
    for (size_t nl; (nl = buf.find('\n')) != std::string::npos; buf.erase(0, nl + 1)) {
      auto j = nlohmann::json::parse(buf.substr(0, nl), nullptr, false);
      if (!j.is_object() || !j.contains("id") || !j.contains("track")) continue;
      const uint64_t id = j["id"].get<uint64_t>();
      std::lock_guard l(sh.mu);
      if (id == 0)
        ++sh.refused;
      else
        sh.published.insert(id);
    }
  }
  ::close(fd);
}

// Takes one complete server frame (never masked, RFC 6455 5.1) off the front of buf: its opcode
// and payload; false when buf holds no whole frame yet.
bool next_server_frame(std::string& buf, uint8_t& op, std::string& payload) {
  if (buf.size() < 2) return false;
  const auto* b = reinterpret_cast<const uint8_t*>(buf.data());
  uint64_t len = b[1] & 0x7F;
  size_t h = 2;
  if (len == 126) {
    if (buf.size() < 4) return false;
    len = (uint64_t(b[2]) << 8) | b[3], h = 4;
  } else if (len == 127) {
    if (buf.size() < 10) return false;
    len = 0;
    for (int i = 0; i < 8; ++i) len = (len << 8) | b[2 + i];
    h = 10;
  }
  if (buf.size() < h + len) return false;
  op = b[0] & 0x0F;
  payload = buf.substr(h, size_t(len));
  buf.erase(0, h + size_t(len));
  return true;
}

// An event seen on the stream (its id; a repeat is counted).
void note_streamed(const std::string& payload, Shared& sh) {
  auto j = nlohmann::json::parse(payload, nullptr, false);
  if (!j.is_object() || !j.contains("id")) return;
  std::lock_guard l(sh.mu);
  if (!sh.streamed.insert(j["id"].get<uint64_t>()).second) ++sh.stream_duplicates;
}

// The reference client: reads every frame, answers pings, reconnects if it is ever dropped.
void reading_client(int port, Shared& sh, const std::atomic<bool>& stop, const std::atomic<bool>& stopping) {
  std::string buf;
  int fd = open_stream(port);
  while (!stop) {
    if (fd < 0 && stopping) break;  // the daemon's shutdown closed us (1001): nothing more comes
    if (fd < 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      fd = open_stream(port);
      std::lock_guard l(sh.mu);
      ++sh.reader_reconnects;
      continue;
    }
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 200) <= 0) continue;
    char tmp[65536];
    ssize_t n = ::recv(fd, tmp, sizeof tmp, 0);
    if (n <= 0) {
      ::close(fd);
      fd = -1;
      continue;
    }
    buf.append(tmp, size_t(n));
    uint8_t op = 0;
    std::string payload;
    while (next_server_frame(buf, op, payload)) {
      if (op == 0x9) {
        send_all(fd, client_frame(0x8A, payload));  // pong
      } else if (op == 0x1) {
        note_streamed(payload, sh);
      } else if (op == 0x8) {
        ::close(fd);
        fd = -1;
        break;
      }
    }
  }
  if (fd >= 0) {
    // Until the daemon's close (1001 at shutdown): the events of its last moments.
    const auto end = Clock::now() + std::chrono::seconds(15);
    while (Clock::now() < end) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 200) <= 0) continue;
      char tmp[65536];
      ssize_t n = ::recv(fd, tmp, sizeof tmp, 0);
      if (n <= 0) break;
      buf.append(tmp, size_t(n));
      uint8_t op = 0;
      std::string payload;
      while (next_server_frame(buf, op, payload))
        if (op == 0x1) note_streamed(payload, sh);
    }
    ::close(fd);
  }
}

// A client that never reads: reconnected whenever the daemon drops it.
void stalled_client(int port, Shared& sh, const std::atomic<bool>& stop) {
  int fd = open_stream(port, 4096);
  while (!stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    if (fd >= 0) {
      pollfd p{fd, POLLRDHUP, 0};
      char c;
      // Closed by the daemon: the peek sees the end (or an error) without reading data.
      (void)c;
      // Closed by the daemon (its FIN or reset), whatever unread data is still in our buffer.
      if (::poll(&p, 1, 0) > 0 && (p.revents & (POLLRDHUP | POLLHUP | POLLERR))) {
        ::close(fd);
        fd = -1;
        std::lock_guard l(sh.mu);
        ++sh.stalled_drops;
      }
    }
    if (fd < 0) fd = open_stream(port, 4096);
  }
  if (fd >= 0) ::close(fd);
}

// A ping flood that never reads, for up to 20 s or until the daemon drops it.
void flood_once(int port, pid_t daemon, Shared& sh) {
  int fd = open_stream(port, 4096);
  if (fd < 0) return;
  timeval tv{1, 0};
  setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  std::string batch;
  for (int i = 0; i < 256; ++i) batch += client_frame(0x89, std::string(125, 'p'));
  const auto end = Clock::now() + std::chrono::seconds(20);
  bool dropped = false;
  long peak = 0;
  while (Clock::now() < end) {
    if (!send_all(fd, batch)) {
      dropped = true;  // the daemon stopped reading it (closed with 1008)
      break;
    }
    peak = std::max(peak, vm_rss_kb(daemon));
  }
  ::close(fd);
  std::lock_guard l(sh.mu);
  ++sh.floods;
  sh.floods_dropped += dropped;
  sh.flood_peak_rss_kb = std::max(sh.flood_peak_rss_kb, peak);
}

// The webhook receiver: a cycle of 60 s up, 20 s down (listener closed), 20 s answering 503.
class FlappingReceiver {
 public:
  explicit FlappingReceiver(Shared& sh) : sh_(sh) {
    listen_fd_ = make_listener(0);
    sockaddr_in a{};
    socklen_t len = sizeof a;
    getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { run(); });
  }
  ~FlappingReceiver() {
    stop_ = true;
    thread_.join();
    if (listen_fd_ >= 0) ::close(listen_fd_);
  }
  int port() const { return port_; }
  void always_up() { always_up_ = true; }

 private:
  static int make_listener(int port) {
    int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    int one = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(uint16_t(port));
    if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(fd, 64) != 0) {
      ::close(fd);
      return -1;
    }
    return fd;
  }
  void run() {
    const auto t0 = Clock::now();
    while (!stop_) {
      const double t = std::chrono::duration<double>(Clock::now() - t0).count();
      const double phase = std::fmod(t, 100.0);
      const bool down = !always_up_ && phase >= 60 && phase < 80;
      if (down && listen_fd_ >= 0) ::close(listen_fd_), listen_fd_ = -1;
      if (!down && listen_fd_ < 0) listen_fd_ = make_listener(port_);
      if (listen_fd_ < 0) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        continue;
      }
      pollfd p{listen_fd_, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      int c = ::accept(listen_fd_, nullptr, nullptr);
      if (c < 0) continue;
      timeval tv{5, 0};
      setsockopt(c, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
      std::string data;
      char buf[8192];
      size_t need = std::string::npos;
      while (need == std::string::npos || data.size() < need) {
        ssize_t n = ::recv(c, buf, sizeof buf, 0);
        if (n <= 0) break;
        data.append(buf, size_t(n));
        size_t end = data.find("\r\n\r\n");
        if (end != std::string::npos && need == std::string::npos) {
          size_t cl = data.find("Content-Length: ");
          if (cl == std::string::npos) cl = data.find("content-length: ");
          need = end + 4 + (cl == std::string::npos ? 0 : size_t(std::atol(data.c_str() + cl + 16)));
        }
      }
      const bool busy = !always_up_ && phase >= 80;
      if (busy) {
        send_all(c, "HTTP/1.1 503 Busy\r\nRetry-After: 2\r\nContent-Length: 0\r\nConnection: close\r\n\r\n");
      } else {
        const size_t end = data.find("\r\n\r\n");
        auto j = end == std::string::npos ? nlohmann::json()
                                          : nlohmann::json::parse(data.substr(end + 4), nullptr, false);
        send_all(c, "HTTP/1.1 200 OK\r\nContent-Length: 2\r\nConnection: close\r\n\r\nok");
        std::lock_guard l(sh_.mu);
        ++sh_.hook_requests;
        if (j.is_object() && j.contains("data") && j["data"].contains("id")) {
          const uint64_t id = j["data"]["id"].get<uint64_t>();
          if (!sh_.hooked.insert(id).second) ++sh_.hook_duplicates;
        }
      }
      ::close(c);
    }
  }
  Shared& sh_;
  int listen_fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false}, always_up_{false};
  std::thread thread_;
};

void write_soak_config(const fs::path& dir, int receiver_port) {
  std::ofstream cfg(dir / "actiond.toml");
  cfg << "[service]\nlisten = \"127.0.0.1:0\"\n\n"
      << "[[service.webhooks]]\nname = \"flapping\"\nurl = \"http://127.0.0.1:" << receiver_port
      << "/hook\"\nevents = [\"track_new\", \"track_lost\", \"action_started\", \"action_ended\"]\n\n"
      << "[service.websocket]\nping_interval_s = 10\n\n"
      << "[service.store]\npath = \"" << (dir / "events.db").string() << "\"\nmax_mb = 0.25\n"
      << "retention_days = 0.007\n\n"  // about 10 minutes
      << "[service.webhook_delivery]\nbackoff_initial_s = 0.5\nbackoff_max_s = 10.0\nmax_attempts = 1000\n";
}

// /api/v1/health every 2 s: the states it went through and the problems it named.
void poll_health(int port, Shared& sh, const std::atomic<bool>& stop) {
  while (!stop) {
    auto [status, body] = http_get(port, "/api/v1/health");
    auto j = nlohmann::json::parse(body, nullptr, false);
    if (j.is_object()) {
      std::lock_guard l(sh.mu);
      ++sh.health_states[std::to_string(status) + " " + j.value("status", "?") + "/" +
                         j.value("camera", "?")];
      if (j.contains("problems"))
        for (auto& p : j["problems"]) {
          std::string s = p.get<std::string>();
          ++sh.problems[s.substr(0, std::min(s.find(':'), s.find(" (")))];
        }
    }
    std::this_thread::sleep_for(std::chrono::seconds(2));
  }
}

struct Sample {
  double t_min;
  long rss_kb;
  double frames, dropped, fps;
};

// The run itself: a sample of the daemon every --sample-s (printed as it comes), a ping flood
// every 5 minutes from 2.5 minutes on.
std::vector<Sample> sample_and_flood(const Options& o, int port, pid_t daemon, Shared& sh) {
  std::vector<Sample> samples;
  const auto t0 = Clock::now();
  const auto end = t0 + std::chrono::duration<double>(o.minutes * 60.0);
  auto next_sample = t0;
  auto next_flood = t0 + std::chrono::seconds(150);
  while (Clock::now() < end) {
    if (Clock::now() >= next_sample) {
      const std::string m = http_get(port, "/metrics").second;
      Sample s{std::chrono::duration<double>(Clock::now() - t0).count() / 60.0, vm_rss_kb(daemon),
               prometheus_sample(m, "actiond_frames_total"),
               prometheus_sample(m, "actiond_dropped_frames_total"), prometheus_sample(m, "actiond_fps")};
      samples.push_back(s);
      std::printf("  %6.1f min  RSS %7.1f MiB  frames %8.0f  dropped %7.0f  fps %5.1f\n", s.t_min,
                  s.rss_kb / 1024.0, s.frames, s.dropped, s.fps);
      std::fflush(stdout);
      next_sample += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.sample_s));
    }
    if (Clock::now() >= next_flood) {
      flood_once(port, daemon, sh);
      next_flood += std::chrono::minutes(5);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return samples;
}

// Waits (at most 3 minutes) until the daemon's webhook queue and inbox are empty; its metrics then.
std::string drain(int port) {
  for (int i = 0; i < 180; ++i) {
    const std::string m = http_get(port, "/metrics").second;
    if (prometheus_sample(m, "actiond_webhook_queue") == 0 &&
        prometheus_sample(m, "actiond_events_waiting") == 0)
      break;
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  return http_get(port, "/metrics").second;
}

// What the run comes to, from what this process saw and the daemon's last metrics.
struct SoakFigures {
  uint64_t stream_missing = 0, hook_missing = 0, lost = 0;
  long warm = 0, peak = 0, last = 0;  // RSS kB
  double growth = 0, frames = 0, dropped = 0;
};

SoakFigures soak_figures(const Options& o, const Shared& sh, const std::vector<Sample>& samples,
                         const std::string& final_metrics, uint64_t last_before_stop) {
  SoakFigures f;
  for (uint64_t id : sh.published) {
    f.stream_missing += !sh.streamed.count(id);
    f.hook_missing += id <= last_before_stop && !sh.hooked.count(id);
  }
  // RSS: after the first quarter (warm-up: the store, the model, the scene) against the rest.
  f.last = samples.empty() ? 0 : samples.back().rss_kb;
  for (auto& s : samples) {
    if (s.t_min >= o.minutes / 4 && f.warm == 0) f.warm = s.rss_kb;
    if (f.warm) f.peak = std::max(f.peak, s.rss_kb);
  }
  f.growth = f.warm ? double(f.peak - f.warm) / double(f.warm) : 0;
  f.dropped = prometheus_sample(final_metrics, "actiond_dropped_frames_total");
  f.frames = prometheus_sample(final_metrics, "actiond_frames_total");
  f.lost = sh.refused + f.stream_missing + f.hook_missing;
  return f;
}

void print_soak(const Options& o, const Shared& sh, const SoakFigures& f, const std::string& final_metrics,
                int status) {
  std::printf("soak result after %.0f minutes (exit status %d):\n", o.minutes,
              WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  std::printf(
      "  RSS: %.1f MiB after warm-up, peak %.1f MiB after it (%+.1f %%), last %.1f MiB; flood peak %.1f "
      "MiB\n",
      f.warm / 1024.0, f.peak / 1024.0, f.growth * 100, f.last / 1024.0, sh.flood_peak_rss_kb / 1024.0);
  std::printf("  frames %.0f, dropped %.0f\n", f.frames, f.dropped);
  std::printf(
      "  events published %zu; lost %llu (refused %llu, missing on the stream %llu, never delivered to the "
      "webhook %llu)\n",
      sh.published.size(), (unsigned long long)f.lost, (unsigned long long)sh.refused,
      (unsigned long long)f.stream_missing, (unsigned long long)f.hook_missing);
  std::printf("  duplicates: stream %llu, webhook %llu (at-least-once; %llu webhook requests acknowledged)\n",
              (unsigned long long)sh.stream_duplicates, (unsigned long long)sh.hook_duplicates,
              (unsigned long long)sh.hook_requests);
  std::printf(
      "  faults: %d floods (%d dropped by the daemon), stalled client dropped %d times, reading client "
      "reconnected %d times\n",
      sh.floods, sh.floods_dropped, sh.stalled_drops, sh.reader_reconnects);
  std::printf("  /health seen:");
  for (auto& [k, n] : sh.health_states) std::printf(" [%s] x%llu", k.c_str(), (unsigned long long)n);
  std::printf("\n  problems seen:");
  for (auto& [k, n] : sh.problems) std::printf(" [%s] x%llu", k.c_str(), (unsigned long long)n);
  std::printf(
      "\n  metrics: store commit failures %.0f, webhook attempt failures %.0f, websocket slow disconnects "
      "%.0f\n",
      prometheus_sample(final_metrics, "actiond_store_commit_failures_total"),
      prometheus_sample(final_metrics, "actiond_webhook_attempt_failures_total"),
      prometheus_sample(final_metrics, "actiond_websocket_slow_disconnects_total"));
}

void write_soak_json(const Options& o, const std::string& input, const Shared& sh,
                     const std::vector<Sample>& samples, const SoakFigures& f) {
  nlohmann::json j;
  j["minutes"] = o.minutes;
  j["input"] = input;
  nlohmann::json rss = nlohmann::json::array();
  for (auto& s : samples)
    rss.push_back({{"t_min", s.t_min},
                   {"rss_kb", s.rss_kb},
                   {"frames", s.frames},
                   {"dropped", s.dropped},
                   {"fps", s.fps}});
  j["samples"] = rss;
  j["rss_growth"] = f.growth;
  j["flood_peak_rss_kb"] = sh.flood_peak_rss_kb;
  j["events_published"] = sh.published.size();
  j["events_lost"] = f.lost;
  j["refused"] = sh.refused;
  j["stream_missing"] = f.stream_missing;
  j["webhook_missing"] = f.hook_missing;
  j["stream_duplicates"] = sh.stream_duplicates;
  j["webhook_duplicates"] = sh.hook_duplicates;
  j["health_states"] = sh.health_states;
  j["problems"] = sh.problems;
  j["frames"] = f.frames;
  j["dropped_frames"] = f.dropped;
  std::ofstream(o.json_path) << j.dump(2) << "\n";
}

int run_soak(const Options& o) {
  const fs::path self = fs::read_symlink("/proc/self/exe").parent_path();
  const std::string actiond = (self / "actiond").string();
  if (!fs::exists(actiond))
    throw std::runtime_error(actiond + " not built (cmake --build ... --target actiond)");
  const fs::path dir = fs::temp_directory_path() / ("actiond-soak-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  Shared sh;
  FlappingReceiver receiver(sh);
  write_soak_config(dir, receiver.port());
  const std::string input =
      "synth:people=" + std::to_string(o.people) +
      ",size=320x240,seed=5,stall_after=120,stall_for=8,stall_every=600,unplug_after=420,unplug_for=6,"
      "unplug_every=600";
  int out_fd = -1, err_fd = -1;
  const pid_t child =
      spawn_piped({actiond, "--config", (dir / "actiond.toml").string(), "--input", input}, out_fd, err_fd);
  std::thread out_reader([&] { read_daemon_stdout(out_fd, sh); });
  std::thread err_reader([&] { read_daemon_stderr(err_fd, sh); });
  const int port = wait_for_port(sh, 60.0);
  if (!port) {
    ::kill(child, SIGKILL);
    ::waitpid(child, nullptr, 0);
    out_reader.join();
    err_reader.join();
    throw std::runtime_error("the daemon did not start serving within 60 s; its log ends with:\n" +
                             sh.log_tail);
  }
  std::printf("soak: %.0f minutes on %s, daemon pid %d port %d, webhook receiver port %d\n", o.minutes,
              input.c_str(), int(child), port, receiver.port());
  std::fflush(stdout);

  std::atomic<bool> stop{false}, stopping{false};
  std::thread reader([&] { reading_client(port, sh, stop, stopping); });
  std::thread stalled([&] { stalled_client(port, sh, stop); });
  std::thread poller([&] { poll_health(port, sh, stop); });
  const std::vector<Sample> samples = sample_and_flood(o, port, child, sh);
  // Drain: the receiver stays up until the daemon's webhook queue is empty.
  receiver.always_up();
  const std::string final_metrics = drain(port);
  uint64_t last_before_stop = 0;
  {
    std::lock_guard l(sh.mu);
    last_before_stop = sh.published.empty() ? 0 : *sh.published.rbegin();
  }
  stopping = true;
  ::kill(child, SIGTERM);
  int status = 0;
  ::waitpid(child, &status, 0);
  stop = true;
  for (std::thread* t : {&reader, &stalled, &poller, &out_reader, &err_reader}) t->join();

  std::lock_guard l(sh.mu);
  const SoakFigures f = soak_figures(o, sh, samples, final_metrics, last_before_stop);
  print_soak(o, sh, f, final_metrics, status);
  if (!o.json_path.empty()) write_soak_json(o, input, sh, samples, f);
  fs::remove_all(dir);
  return f.lost == 0 && f.growth <= 0.10 ? 0 : 1;
}

void add_soak_options(CLI::App& sub, Options& o) {
  using actiond::tools::at_least;
  sub.add_option("--minutes", o.minutes, "length of the run (default 60)")->check(at_least(0.0));
  sub.add_option("--people", o.people, "people in the synthetic camera's room (default 3)")
      ->check(at_least(0));
  sub.add_option("--sample-s", o.sample_s, "seconds between samples (default 30)")->check(at_least(0.0));
  sub.add_option("--json", o.json_path, "also write the figures as JSON");
}

actiond::tools::Register reg(
    "soak", "the daemon for --minutes on a faulty live synthetic camera: RSS, drops, events lost",
    actiond::tools::options_then(add_soak_options, run_soak));
}  // namespace
