// actiond-bench service: the service under load, on loopback only, bounded in time.
//
//   actiond-bench service [--clients 100] [--rps 1000] [--seconds 10] [--fps 30] [--json FILE]
//     forks a server process that publishes what a 30 fps pipeline would (track and status
//     updates every frame, events at --events-per-s) and measures publish() latency; this
//     process runs --clients WebSocket clients, one client that never reads, and a REST load of
//     --rps requests per second. Prints delivery, REST and publish figures and the server's
//     peak memory (VmHWM).
//   actiond-bench service serve [--seconds 20] [--events-per-s 30] [--listen 127.0.0.1:0]
//     a server publishing synthetic events (for tests/e2e/service_ws.sh): prints "port N".
//   actiond-bench service daemon [--clients 100] [--rps 1000] [--recording FILE.rgbd]
//                                [--send-buffer BYTES] [--max-seconds 120] [--json FILE]
//     the real daemon: runs `actiond` from this program's folder on a recording paced at its
//     frame rate (default: a 3-person, 30 s synthetic scene, seed 7, made once with actiond-synth
//     in the temp folder) under the same load: --clients WebSocket clients, one that never
//     reads, --rps REST requests/s. Reports the daemon's frames, dropped frames and fps (from
//     /api/v1/metrics and its summary line), how late each frame was done against the
//     recording's clock (a live camera drops frames once the pipeline is 4 frames behind), REST
//     latency, WebSocket completeness per client and the daemon's peak memory (VmHWM).
//     `--clients 0 --rps 0` is the baseline without load.
#include "actiond/core/clock.hpp"
#include "actiond/core/log.hpp"
#include "actiond/service/server.hpp"
#include "bench/bench_daemon.hpp"
#include "bench/bench_util.hpp"
#include "common/subcommands.hpp"

#include <nlohmann/json.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace {

using namespace actiond::bench;

using namespace actiond;
using Clock = std::chrono::steady_clock;

struct Options {
  int clients = 100, rps = 1000, fps = 30;
  double seconds = 10, events_per_s = 30;
  std::string json, listen = "127.0.0.1:0";
  std::string mode;  // "serve", "daemon", or empty: the synthetic publisher under load
  std::string recording;
  int send_buffer = 0;  // daemon: [service.websocket] send_buffer_bytes (0 = the default)
  double max_seconds = 120;
};

// Out-of-range numbers are brought into range (CLI::Bound), as this bench always did.
void add_service_options(CLI::App& sub, Options& o) {
  sub.add_option("MODE", o.mode,
                 "serve: a server publishing synthetic events, printing \"port N\"; daemon: the real "
                 "daemon on a recording; none: a synthetic publisher under load")
      ->check(CLI::IsMember({"serve", "daemon"}));
  sub.add_option("--clients", o.clients, "WebSocket clients (default 100)")->transform(CLI::Bound(0, 1000));
  sub.add_option("--rps", o.rps, "REST requests per second (default 1000)")->transform(CLI::Bound(0, 20000));
  sub.add_option("--seconds", o.seconds, "seconds of load (default 10)")->transform(CLI::Bound(0.5, 120.0));
  sub.add_option("--fps", o.fps, "frames/s of the synthetic publisher (default 30)")
      ->transform(CLI::Bound(1, 240));
  sub.add_option("--events-per-s", o.events_per_s, "synthetic events per second (default 30)")
      ->transform(CLI::Bound(0.0, 10000.0));
  sub.add_option("--listen", o.listen, "serve: 127.0.0.1:PORT (default 127.0.0.1:0, loopback only)")
      ->check([](const std::string& s) {
        return s.rfind("127.0.0.1:", 0) == 0 ? "" : "must be on 127.0.0.1 (loopback only)";
      });
  sub.add_option("--recording", o.recording, "daemon: FILE.rgbd (default: a 3-person 30 s synthetic scene)");
  sub.add_option("--send-buffer", o.send_buffer,
                 "daemon: the WebSocket send buffer, bytes (default: the daemon's)")
      ->transform(CLI::Bound(4096, 64 << 20));
  sub.add_option("--max-seconds", o.max_seconds, "daemon: at most this long (default 120)")
      ->transform(CLI::Bound(5.0, 600.0));
  sub.add_option("--json", o.json, "also write the figures as JSON");
}

const char* const actions[] = {"walking", "standing", "pointing", "waving", "sitting_down", "getting_up"};

// The server side: what the daemon's pipeline thread would do at `fps`, plus publish latency.
nlohmann::json run_server(const Options& o, const std::function<void(int)>& on_port) {
  service::ServiceParams p;
  p.listen = o.listen;
  auto dir = std::filesystem::temp_directory_path() / ("actiond-bench-service-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  p.store_path = (dir / "events.db").string();
  p.max_connections = 4096;
  p.ws_max_clients = 2048;
  service::Server server(p);
  server.start();
  on_port(server.port());
  std::vector<double> publish_us, tracks_us;
  publish_us.reserve(size_t(o.seconds * o.events_per_s) + 16);
  tracks_us.reserve(size_t(o.seconds * o.fps) + 16);
  const auto start = Clock::now();
  const auto frame = std::chrono::nanoseconds(int64_t(1e9 / o.fps));
  double event_credit = 0;
  uint64_t n = 0;
  for (auto next = start; Clock::now() - start < std::chrono::duration<double>(o.seconds);
       next += frame, ++n) {
    std::this_thread::sleep_until(next);
    std::vector<service::TrackSnapshot> tracks(3);
    for (size_t i = 0; i < tracks.size(); ++i) {
      tracks[i].id = i + 1;
      tracks[i].position = {float(i), 2.0f, 0.9f};
      tracks[i].action = actions[(n / 60 + i) % 6];
      tracks[i].confidence = 0.8;
    }
    service::StatusSnapshot st;
    st.camera_state = "connected";
    st.camera_ok = true;
    st.fps = o.fps;
    st.frames = n;
    st.people = 3;
    st.model = "bench";
    st.stage_latency_s = {{"perception", 0.004}, {"tracking", 0.001}, {"flow", 0.01}, {"recognition", 0.002}};
    int64_t t0 = monotonic_ns();
    server.update_tracks(std::move(tracks));
    server.update_status(std::move(st));
    tracks_us.push_back((monotonic_ns() - t0) * 1e-3);
    for (event_credit += o.events_per_s / o.fps; event_credit >= 1; event_credit -= 1) {
      service::Event e;
      e.type = n % 2 ? service::EventType::action_started : service::EventType::action_ended;
      e.track = 1 + n % 3;
      e.action = actions[n % 6];
      e.confidence = 0.85;
      e.start_time = wall_seconds();  // the clients measure delivery latency from it
      if (e.type == service::EventType::action_ended) e.end_time = e.start_time;
      e.position = {1, 2, 0.9f};
      int64_t p0 = monotonic_ns();
      server.publish(std::move(e));
      publish_us.push_back((monotonic_ns() - p0) * 1e-3);
    }
  }
  server.stop(std::chrono::seconds(2));
  auto c = server.counters();  // after stop(): every published event is committed and sent
  std::filesystem::remove_all(dir);
  return {
      {"published", c.events_published},
      {"committed", c.events_committed},
      {"refused", c.events_refused},
      {"publish_us_p50", percentile(publish_us, 0.5)},
      {"publish_us_p99", percentile(publish_us, 0.99)},
      {"publish_us_max", publish_us.empty() ? 0 : *std::max_element(publish_us.begin(), publish_us.end())},
      {"update_us_max", tracks_us.empty() ? 0 : *std::max_element(tracks_us.begin(), tracks_us.end())},
      {"ws_slow_disconnects", c.ws_slow_disconnects},
      {"http_requests", c.http_requests},
      {"http_errors", c.http_errors},
      {"server_vm_hwm_kb", vm_hwm_kb()}};
}

int connect_to(int port, int rcvbuf = 0) {
  int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (rcvbuf) setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
  timeval tv{5, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  int one = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(uint16_t(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0)
    throw std::runtime_error("connect failed");
  return fd;
}

// Opens a WebSocket; returns the fd after the 101 (throws otherwise).
int open_ws(int port, int rcvbuf = 0) {
  int fd = connect_to(port, rcvbuf);
  std::string req =
      "GET /api/v1/stream HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n";
  if (::send(fd, req.data(), req.size(), MSG_NOSIGNAL) != ssize_t(req.size()))
    throw std::runtime_error("send failed");
  std::string head;
  char c;
  while (head.size() < 4096 && ::recv(fd, &c, 1, 0) == 1) {
    head += c;
    if (head.size() >= 4 && head.compare(head.size() - 4, 4, "\r\n\r\n") == 0) break;
  }
  if (head.rfind("HTTP/1.1 101", 0) != 0)
    throw std::runtime_error("WebSocket handshake refused: " + head.substr(0, 40));
  return fd;
}

struct WsStats {
  std::vector<uint64_t> messages;
  std::vector<double> latency_ms;
  std::vector<std::vector<uint64_t>> ids;  // with `keep_ids`: the event ids each client got
};

// Reads every client with poll() on one thread; parses frames and the event's start_time
// (and, with `keep_ids`, every event's id). Runs until `until` or until `stop` is set.
WsStats read_clients(const std::vector<int>& fds, Clock::time_point until,
                     const std::atomic<bool>* stop = nullptr, bool keep_ids = false) {
  WsStats s;
  s.messages.assign(fds.size(), 0);
  s.ids.resize(fds.size());
  std::vector<std::string> buf(fds.size());
  std::vector<pollfd> pfds;
  for (int fd : fds) pfds.push_back({fd, POLLIN, 0});
  char tmp[65536];
  while (Clock::now() < until && !(stop && *stop)) {
    if (std::all_of(pfds.begin(), pfds.end(), [](const pollfd& p) { return p.fd < 0; })) break;  // all closed
    if (::poll(pfds.data(), pfds.size(), 50) <= 0) continue;
    for (size_t i = 0; i < pfds.size(); ++i) {
      if (!(pfds[i].revents & (POLLIN | POLLHUP))) continue;
      ssize_t n = ::recv(pfds[i].fd, tmp, sizeof tmp, MSG_DONTWAIT);
      if (n <= 0) {
        pfds[i].fd = -1;
        continue;
      }
      buf[i].append(tmp, size_t(n));
      for (;;) {
        auto& b = buf[i];
        if (b.size() < 2) break;
        const uint8_t* p = reinterpret_cast<const uint8_t*>(b.data());
        size_t len = p[1] & 0x7F, h = 2;
        if (len == 126) {
          if (b.size() < 4) break;
          len = (size_t(p[2]) << 8) | p[3], h = 4;
        } else if (len == 127) {
          break;  // the bench's events are small
        }
        if (b.size() < h + len) break;
        if ((p[0] & 0x0F) == 0x1) {
          ++s.messages[i];
          if (keep_ids) {  // the id without a full parse: the reader keeps up with 100 clients
            const std::string_view msg(b.data() + h, len);
            const size_t at = msg.find("\"id\":");
            if (at != std::string_view::npos)
              s.ids[i].push_back(std::strtoull(msg.data() + at + 5, nullptr, 10));
          }
          if (i % 10 == 0) {  // latency from a tenth of the clients is enough
            auto j = nlohmann::json::parse(b.substr(h, len), nullptr, false);
            if (j.is_object()) s.latency_ms.push_back((wall_seconds() - j["start_time"].get<double>()) * 1e3);
          }
        }
        b.erase(0, h + len);
      }
    }
  }
  return s;
}

struct RestStats {
  std::atomic<uint64_t> ok{0}, errors{0};
  std::mutex mu;
  std::vector<double> latency_ms;
};

// One keep-alive connection issuing `rate` requests per second until `until`.
void rest_worker(int port, double rate, Clock::time_point until, RestStats& st, int seed,
                 const std::atomic<bool>* stop = nullptr) {
  const char* targets[] = {"/api/v1/tracks", "/api/v1/health", "/api/v1/events?limit=10", "/api/v1/actions",
                           "/api/v1/metrics"};
  std::vector<double> lat;
  int fd = -1;
  std::string buf;
  const auto period = std::chrono::duration<double>(1.0 / rate);
  auto next = Clock::now();
  for (int k = seed; Clock::now() < until && !(stop && *stop); ++k) {
    next += std::chrono::duration_cast<Clock::duration>(period);
    std::this_thread::sleep_until(next);
    try {
      if (fd < 0) fd = connect_to(port), buf.clear();
      std::string req = std::string("GET ") + targets[k % 5] + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
      auto t0 = Clock::now();
      if (::send(fd, req.data(), req.size(), MSG_NOSIGNAL) != ssize_t(req.size()))
        throw std::runtime_error("send");
      // Read one response (Content-Length framed).
      size_t need = std::string::npos;
      char tmp[16384];
      for (;;) {
        size_t he = buf.find("\r\n\r\n");
        if (he != std::string::npos && need == std::string::npos) {
          size_t cl = buf.find("Content-Length: ");
          need = he + 4 + (cl != std::string::npos && cl < he ? std::stoul(buf.substr(cl + 16)) : 0);
        }
        if (need != std::string::npos && buf.size() >= need) break;
        ssize_t n = ::recv(fd, tmp, sizeof tmp, 0);
        if (n <= 0) throw std::runtime_error("recv");
        buf.append(tmp, size_t(n));
      }
      const bool ok = buf.rfind("HTTP/1.1 200", 0) == 0;
      buf.erase(0, need);
      lat.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      ok ? ++st.ok : ++st.errors;
    } catch (const std::exception&) {
      ++st.errors;
      if (fd >= 0) ::close(fd);
      fd = -1;
    }
  }
  if (fd >= 0) ::close(fd);
  std::lock_guard l(st.mu);
  st.latency_ms.insert(st.latency_ms.end(), lat.begin(), lat.end());
}

int serve(const Options& o) {
  auto stats = run_server(o, [](int port) {
    std::printf("port %d\n", port);
    std::fflush(stdout);
  });
  std::printf("%s\n", stats.dump().c_str());
  return 0;
}

// The load on a server: --clients WebSocket clients read on one thread, one client that never
// reads, and REST workers sharing --rps requests per second.
class ClientLoad {
 public:
  // Connects the clients, the one that never reads last.
  ClientLoad(int port, int clients) : port_(port) {
    for (int i = 0; i < clients; ++i) fds_.push_back(open_ws(port));
    stalled_ = open_ws(port, 4096);  // never reads
  }
  // Reads the clients until `ws_until` and runs the REST workers until `rest_until`; both also
  // end once `*stop` is set.
  void start(int rps, Clock::time_point ws_until, Clock::time_point rest_until,
             const std::atomic<bool>* stop) {
    reader_ = std::thread([=, this] { ws = read_clients(fds_, ws_until, stop, /*keep_ids=*/true); });
    const int n_workers = rps > 0 ? std::max(1, std::min(8, rps / 100)) : 0;
    for (int w = 0; w < n_workers; ++w)
      workers_.emplace_back(
          [=, this] { rest_worker(port_, double(rps) / n_workers, rest_until, rest, w, stop); });
  }
  // The workers, then the reader.
  void join() {
    for (auto& t : workers_) t.join();
    reader_.join();
  }
  void close() {
    for (int fd : fds_) ::close(fd);
    ::close(stalled_);
  }

  WsStats ws;
  RestStats rest;

 private:
  int port_;
  std::vector<int> fds_;
  int stalled_ = -1;
  std::thread reader_;
  std::vector<std::thread> workers_;
};

// Forks the synthetic publisher (run_server): returns its pid; it writes its port, then its
// figures (a length and the JSON), to `from_child`.
pid_t fork_server(const Options& o, int& from_child) {
  int to_parent[2];
  if (::pipe(to_parent) != 0) throw std::runtime_error("pipe");
  pid_t child = ::fork();
  if (child < 0) throw std::runtime_error("fork");
  if (child == 0) {
    ::close(to_parent[0]);
    int code = 0;
    try {
      auto stats = run_server(o, [&](int port) {
        if (::write(to_parent[1], &port, sizeof port) != sizeof port) ::_exit(1);
      });
      std::string s = stats.dump();
      uint32_t len = uint32_t(s.size());
      if (::write(to_parent[1], &len, sizeof len) != sizeof len ||
          ::write(to_parent[1], s.data(), len) != ssize_t(len))
        code = 1;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "server: %s\n", e.what());
      code = 1;
    }
    ::_exit(code);
  }
  ::close(to_parent[1]);
  from_child = to_parent[0];
  return child;
}

// The publisher's figures, once it has stopped (a length, then the JSON); closes `fd`.
std::string read_server_report(int fd) {
  uint32_t len = 0;
  std::string server_json;
  if (::read(fd, &len, sizeof len) == sizeof len) {
    server_json.resize(len);
    size_t off = 0;
    while (off < len) {
      ssize_t n = ::read(fd, server_json.data() + off, len - off);
      if (n <= 0) break;
      off += size_t(n);
    }
  }
  ::close(fd);
  return server_json;
}

double max_of(const std::vector<double>& v) { return v.empty() ? 0 : *std::max_element(v.begin(), v.end()); }

nlohmann::json load_figures(const Options& o, const nlohmann::json& srv, const ClientLoad& load) {
  const uint64_t committed = srv["committed"];
  // Complete: from its first message on, a client got every event up to the last one (ids of a
  // fresh store are 1, 2, ...; events published while the 100 clients were connecting are
  // not counted against the late ones).
  uint64_t complete = 0, min_msgs = UINT64_MAX;
  for (size_t i = 0; i < load.ws.ids.size(); ++i) {
    const auto& ids = load.ws.ids[i];
    complete += !ids.empty() && ids.back() == committed && ids.size() == committed - ids.front() + 1;
    min_msgs = std::min(min_msgs, load.ws.messages[i]);
  }
  const auto& ws = load.ws;
  const auto& rest = load.rest;
  return {
      {"clients", o.clients},
      {"seconds", o.seconds},
      {"fps", o.fps},
      {"events_per_s", o.events_per_s},
      {"rest_target_rps", o.rps},
      {"server", srv},
      {"ws_clients_with_every_event", complete},
      {"ws_min_messages", o.clients ? min_msgs : 0},
      {"ws_delivery_ms_p50", percentile(ws.latency_ms, 0.5)},
      {"ws_delivery_ms_p99", percentile(ws.latency_ms, 0.99)},
      {"ws_delivery_ms_max", max_of(ws.latency_ms)},
      {"rest_ok", rest.ok.load()},
      {"rest_errors", rest.errors.load()},
      {"rest_rps", double(rest.ok.load()) / (o.seconds - 0.3)},
      {"rest_ms_p50", percentile(rest.latency_ms, 0.5)},
      {"rest_ms_p99", percentile(rest.latency_ms, 0.99)},
      {"rest_ms_max", max_of(rest.latency_ms)},
  };
}

void print_load(const Options& o, const nlohmann::json& out) {
  const nlohmann::json& srv = out["server"];
  std::printf(
      "service load: %d WebSocket clients + 1 stalled, %d REST req/s target, %d fps, %.0f events/s, %.1f s\n",
      o.clients, o.rps, o.fps, o.events_per_s, o.seconds);
  std::printf("  publish():        p50 %.1f us  p99 %.1f us  max %.1f us  (%llu events, %llu refused)\n",
              srv["publish_us_p50"].get<double>(), srv["publish_us_p99"].get<double>(),
              srv["publish_us_max"].get<double>(), (unsigned long long)srv["published"].get<uint64_t>(),
              (unsigned long long)srv["refused"].get<uint64_t>());
  std::printf("  update_tracks+status: max %.1f us\n", srv["update_us_max"].get<double>());
  std::printf(
      "  WebSocket:        %llu/%d clients got all %llu events; delivery p50 %.2f ms p99 %.2f ms max %.2f "
      "ms\n",
      (unsigned long long)out["ws_clients_with_every_event"].get<uint64_t>(), o.clients,
      (unsigned long long)srv["committed"].get<uint64_t>(), out["ws_delivery_ms_p50"].get<double>(),
      out["ws_delivery_ms_p99"].get<double>(), out["ws_delivery_ms_max"].get<double>());
  std::printf("  stalled client:   %llu slow disconnect(s)\n",
              (unsigned long long)srv["ws_slow_disconnects"].get<uint64_t>());
  std::printf("  REST:             %.0f req/s ok, %llu errors; p50 %.2f ms p99 %.2f ms max %.2f ms\n",
              out["rest_rps"].get<double>(), (unsigned long long)out["rest_errors"].get<uint64_t>(),
              out["rest_ms_p50"].get<double>(), out["rest_ms_p99"].get<double>(),
              out["rest_ms_max"].get<double>());
  std::printf("  server peak RSS:  %.1f MiB (VmHWM)\n", srv["server_vm_hwm_kb"].get<double>() / 1024.0);
}

int load(const Options& o) {
  int from_server = -1;
  const pid_t child = fork_server(o, from_server);
  int port = 0;
  if (::read(from_server, &port, sizeof port) != sizeof port)
    throw std::runtime_error("the server did not start");
  // REST load ends just before the server stops (refused connections are not its latency); the
  // clients read until the server has closed them after its last event.
  const auto start = Clock::now();
  const auto rest_until =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.seconds - 0.3));
  const auto until =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.seconds + 3.0));
  ClientLoad load(port, o.clients);
  load.start(o.rps, until, rest_until, nullptr);
  load.join();
  const std::string server_json = read_server_report(from_server);
  int status = 0;
  ::waitpid(child, &status, 0);
  load.close();
  auto srv = nlohmann::json::parse(server_json, nullptr, false);
  if (!srv.is_object()) throw std::runtime_error("the server process reported nothing");
  const nlohmann::json out = load_figures(o, srv, load);
  print_load(o, out);
  if (!o.json.empty()) std::ofstream(o.json) << out.dump(2) << "\n";
  return 0;
}

// ---- daemon mode: the real actiond on a paced recording ----

std::filesystem::path self_dir() { return std::filesystem::read_symlink("/proc/self/exe").parent_path(); }

// Runs a program to completion; throws with its name when it fails.
void run_program(const std::vector<std::string>& argv) {
  pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork");
  if (pid == 0) {
    std::vector<char*> a;
    for (auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    ::execv(a[0], a.data());
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) throw std::runtime_error(argv[0] + " failed");
}

// The default recording: made once, then reused (the synthetic world is deterministic).
std::string default_recording() {
  auto dir = std::filesystem::temp_directory_path() / "actiond-bench-scene-p3-30s-seed7";
  auto file = dir / "scene.rgbd";
  if (std::filesystem::exists(file)) return file.string();
  std::filesystem::create_directories(dir);
  auto tmp = dir / "scene.partial.rgbd";
  std::printf("making the recording %s (once) ...\n", file.c_str());
  std::fflush(stdout);
  run_program({(self_dir() / "actiond-synth").string(), "scene", "--people", "3", "--seconds", "30", "--seed",
               "7", "--no-flow-truth", "--out", tmp.string()});
  std::filesystem::rename(tmp, file);
  return file.string();
}

// What the daemon prints, read as it comes: frame lines (timed on arrival), events, the summary.
struct DaemonOutput {
  std::mutex mu;
  std::vector<std::pair<double, double>> frames;  // (stream time t, arrival on the monotonic clock)
  uint64_t events = 0;
  nlohmann::json summary;
  std::string log_tail;  // stderr, the last few kB (shown when something fails)
  int port = 0;
};

void read_stdout(int fd, DaemonOutput& out) {
  std::string buf;
  char tmp[65536];
  for (ssize_t n; (n = ::read(fd, tmp, sizeof tmp)) > 0;) {
    const double now = monotonic_ns() * 1e-9;
    buf.append(tmp, size_t(n));
    for (size_t eol; (eol = buf.find('\n')) != std::string::npos; buf.erase(0, eol + 1)) {
      auto j = nlohmann::json::parse(buf.substr(0, eol), nullptr, false);
      if (!j.is_object()) continue;
      std::lock_guard l(out.mu);
      const std::string type = j.value("type", "");
      if (type == "frame")
        out.frames.emplace_back(j["t"].get<double>(), now);
      else if (type == "summary")
        out.summary = j;
      else
        ++out.events;
    }
  }
  ::close(fd);
}

void write_daemon_config(const std::filesystem::path& dir, int send_buffer) {
  std::ofstream cfg(dir / "actiond.toml");
  cfg << "[service]\nlisten = \"127.0.0.1:0\"\n\n[service.store]\npath = \"" << (dir / "events.db").string()
      << "\"\n";
  if (send_buffer) cfg << "\n[service.websocket]\nsend_buffer_bytes = " << send_buffer << "\n";
}

// The id of the newest stored event (0: none).
uint64_t newest_event_id(int port) {
  auto newest = nlohmann::json::parse(bench::http_get(port, "/api/v1/events?limit=1").second, nullptr, false);
  return newest.is_object() && !newest["events"].empty() ? newest["events"][0]["id"].get<uint64_t>() : 0;
}

// Waits until the recording has ended (the daemon keeps serving it), at most `max_seconds`: the
// camera state last seen.
std::string wait_for_end(int port, double max_seconds) {
  const auto start = Clock::now();
  std::string camera;
  while (Clock::now() - start < std::chrono::duration<double>(max_seconds)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
    auto h = nlohmann::json::parse(bench::http_get(port, "/api/v1/health").second, nullptr, false);
    camera = h.is_object() ? h.value("camera", "") : "";
    if (camera == "ended" || camera == "failed") break;
  }
  return camera;
}

// Every stored event after `id0`, oldest first (paged).
std::vector<uint64_t> stored_ids_after(int port, uint64_t id0) {
  std::vector<uint64_t> ids;
  for (uint64_t cursor = id0;;) {
    auto page = nlohmann::json::parse(
        bench::http_get(port, "/api/v1/events?order=asc&limit=1000&cursor=" + std::to_string(cursor)).second,
        nullptr, false);
    if (!page.is_object()) break;
    for (auto& e : page["events"]) ids.push_back(e["id"].get<uint64_t>());
    if (page["next_cursor"].is_null()) break;
    cursor = page["next_cursor"].get<uint64_t>();
  }
  return ids;
}

// Lateness of each frame against the recording's clock. A paced frame is never done before it is
// due, so the least late frame fixes the origin (it is late by its processing time only).
struct Pacing {
  std::vector<double> late_ms;
  size_t would_drop = 0;  // a live camera's queue holds 4 frames: later than that, frames are lost
  double play_s = 0;
};

Pacing pacing_of(const std::vector<std::pair<double, double>>& frames) {
  Pacing p;
  double origin = INFINITY;
  for (auto& [t, arrival] : frames) origin = std::min(origin, arrival - t);
  for (auto& [t, arrival] : frames) p.late_ms.push_back((arrival - t - origin) * 1e3);
  double period_s = 1.0 / 30;
  if (frames.size() > 1) period_s = (frames.back().first - frames.front().first) / double(frames.size() - 1);
  for (double l : p.late_ms) p.would_drop += l > 4 * period_s * 1e3;
  p.play_s = frames.size() > 1 ? frames.back().second - frames.front().second : 0;
  return p;
}

// How many clients got exactly the `expected` events after `id0`, and the lowest share of them
// any client got.
std::pair<size_t, double> completeness(const WsStats& ws, uint64_t id0,
                                       const std::vector<uint64_t>& expected) {
  size_t complete = 0;
  double min_share = 1;
  for (auto& got : ws.ids) {
    std::vector<uint64_t> after;
    for (uint64_t id : got)
      if (id > id0) after.push_back(id);
    complete += after == expected;
    size_t hit = 0;
    for (uint64_t id : expected) hit += std::binary_search(after.begin(), after.end(), id);
    min_share = std::min(min_share, expected.empty() ? 1.0 : double(hit) / double(expected.size()));
  }
  return {complete, min_share};
}

struct DaemonRun {
  std::string recording, metrics;
  uint64_t id0 = 0;
  std::vector<uint64_t> expected;  // the events stored while the clients were connected
  double load_s = 0;
  long hwm_kb = 0;
  int status = 0;
};

nlohmann::json daemon_figures(const Options& o, const DaemonRun& run, const DaemonOutput& dout,
                              const ClientLoad& load) {
  const Pacing pacing = pacing_of(dout.frames);
  const auto [complete, min_share] = completeness(load.ws, run.id0, run.expected);
  const nlohmann::json sm = dout.summary.is_object() ? dout.summary : nlohmann::json::object();
  const auto& rest = load.rest;
  return {
      {"recording", run.recording},
      {"clients", o.clients},
      {"rest_target_rps", o.rps},
      {"frames", sm.value("frames", uint64_t(0))},
      {"dropped_frames", sm.value("dropped_frames", uint64_t(0))},
      {"dropped_frames_metric", prometheus_sample(run.metrics, "actiond_dropped_frames_total")},
      {"pipeline_fps", sm.value("fps", 0.0)},
      {"stage_total_ms",
       prometheus_sample(run.metrics, "actiond_stage_latency_recent_seconds{stage=\"total\"}") * 1e3},
      {"play_seconds", pacing.play_s},
      {"recording_seconds", dout.frames.empty() ? 0.0 : dout.frames.back().first},
      {"frame_late_ms_p50", percentile(pacing.late_ms, 0.5)},
      {"frame_late_ms_p99", percentile(pacing.late_ms, 0.99)},
      {"frame_late_ms_max", max_of(pacing.late_ms)},
      {"frames_late_beyond_queue", pacing.would_drop},
      {"events_during_load", run.expected.size()},
      {"events_total", dout.events},
      {"ws_clients_with_every_event", complete},
      {"ws_min_share", min_share},
      {"ws_slow_disconnects", prometheus_sample(run.metrics, "actiond_websocket_slow_disconnects_total")},
      {"rest_ok", rest.ok.load()},
      {"rest_errors", rest.errors.load()},
      {"rest_rps", double(rest.ok.load()) / run.load_s},
      {"rest_ms_p50", percentile(rest.latency_ms, 0.5)},
      {"rest_ms_p99", percentile(rest.latency_ms, 0.99)},
      {"rest_ms_max", max_of(rest.latency_ms)},
      {"daemon_vm_hwm_kb", run.hwm_kb},
      {"daemon_exit", WIFEXITED(run.status) ? WEXITSTATUS(run.status) : -1},
  };
}

void print_daemon_load(const Options& o, const nlohmann::json& out) {
  std::printf("daemon under load: %s, %d WebSocket clients + 1 stalled, %d REST req/s target\n",
              out["recording"].get<std::string>().c_str(), o.clients, o.rps);
  std::printf(
      "  frames:           %llu processed, %llu dropped (metric %.0f); pipeline %.1f fps, %.1f ms/frame\n",
      (unsigned long long)out["frames"].get<uint64_t>(),
      (unsigned long long)out["dropped_frames"].get<uint64_t>(), out["dropped_frames_metric"].get<double>(),
      out["pipeline_fps"].get<double>(), out["stage_total_ms"].get<double>());
  std::printf(
      "  pacing:           %.1f s of recording played in %.1f s; frame done late p50 %.1f ms p99 %.1f ms max "
      "%.1f ms;"
      " %zu frames later than the 4-frame queue\n",
      out["recording_seconds"].get<double>(), out["play_seconds"].get<double>(),
      out["frame_late_ms_p50"].get<double>(), out["frame_late_ms_p99"].get<double>(),
      out["frame_late_ms_max"].get<double>(), out["frames_late_beyond_queue"].get<size_t>());
  std::printf(
      "  WebSocket:        %zu/%d clients got all %zu events published while connected (lowest share %.3f); "
      "%.0f slow disconnect(s)\n",
      out["ws_clients_with_every_event"].get<size_t>(), o.clients, out["events_during_load"].get<size_t>(),
      out["ws_min_share"].get<double>(), out["ws_slow_disconnects"].get<double>());
  std::printf("  REST:             %.0f req/s ok, %llu errors; p50 %.2f ms p99 %.2f ms max %.2f ms\n",
              out["rest_rps"].get<double>(), (unsigned long long)out["rest_errors"].get<uint64_t>(),
              out["rest_ms_p50"].get<double>(), out["rest_ms_p99"].get<double>(),
              out["rest_ms_max"].get<double>());
  std::printf("  daemon peak RSS:  %.1f MiB (VmHWM); exit status %d\n",
              double(out["daemon_vm_hwm_kb"].get<long>()) / 1024.0, out["daemon_exit"].get<int>());
}

int daemon_load(const Options& o) {
  const std::string actiond = (self_dir() / "actiond").string();
  if (!std::filesystem::exists(actiond))
    throw std::runtime_error(actiond + " not built (cmake --build ... --target actiond)");
  DaemonRun run;
  run.recording = o.recording.empty() ? default_recording() : o.recording;
  auto dir = std::filesystem::temp_directory_path() / ("actiond-bench-daemon-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  write_daemon_config(dir, o.send_buffer);
  int out_fd = -1, err_fd = -1;
  const pid_t child = bench::spawn_piped(
      {actiond, "--config", (dir / "actiond.toml").string(), "--input", run.recording, "--print", "frames"},
      out_fd, err_fd);
  DaemonOutput dout;
  std::thread out_reader([&] { read_stdout(out_fd, dout); });
  std::thread err_reader([&] { bench::read_daemon_stderr(err_fd, dout); });
  const int port = bench::wait_for_port(dout, 30.0);
  if (!port) {
    ::kill(child, SIGKILL);
    ::waitpid(child, nullptr, 0);
    out_reader.join();
    err_reader.join();
    std::filesystem::remove_all(dir);
    throw std::runtime_error("the daemon did not start serving within 30 s; the daemon's log ends with:\n" +
                             dout.log_tail);
  }

  // The load: clients first (the recording is already playing), then the REST workers.
  ClientLoad load(port, o.clients);
  run.id0 = newest_event_id(port);
  std::atomic<bool> stop{false};
  const auto never = Clock::now() + std::chrono::hours(1);
  load.start(o.rps, never, never, &stop);
  const auto load_start = Clock::now();
  const std::string camera = wait_for_end(port, o.max_seconds);
  run.load_s = std::chrono::duration<double>(Clock::now() - load_start).count();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the last events reach the clients
  stop = true;
  load.join();
  run.metrics = bench::http_get(port, "/api/v1/metrics").second;
  run.expected = stored_ids_after(port, run.id0);
  run.hwm_kb = vm_hwm_kb(child);
  ::kill(child, SIGTERM);
  ::waitpid(child, &run.status, 0);
  out_reader.join();
  err_reader.join();
  load.close();
  std::filesystem::remove_all(dir);
  if (camera != "ended")
    throw std::runtime_error("the recording did not end within --max-seconds (camera: " + camera + ")");
  const nlohmann::json out = daemon_figures(o, run, dout, load);
  print_daemon_load(o, out);
  if (!o.json.empty()) std::ofstream(o.json) << out.dump(2) << "\n";
  return 0;
}

int bench_service(const Options& o) {
  log::set_level("warn");
  std::signal(SIGPIPE, SIG_IGN);
  if (o.mode == "daemon") return daemon_load(o);
  return o.mode == "serve" ? serve(o) : load(o);
}

actiond::tools::Register reg("service",
                             "REST + WebSocket under load on loopback: a synthetic publisher, the real "
                             "daemon on a recording ('daemon'), or a 'serve' mode",
                             actiond::tools::options_then(add_service_options, bench_service));

}  // namespace
