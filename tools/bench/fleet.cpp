// actiond-bench fleet: many cameras publishing to one local mosquitto (started here on a free
// loopback port, stopped at the end), and a subscriber in this process that times every event.
//
//   actiond-bench fleet --boxes N [--seconds 30] [--speed 1] [--recording FILE.rgbd] [--json FILE]
//     N camera boxes in this process, each the daemon's whole service side: a service::Server
//     (its own SQLite store, REST on an ephemeral port) and a service::MqttPublisher, fed with
//     what the pipeline made of the recording (its events and its people every 250 ms, taken
//     once by running app::Pipeline on the recording), replayed at the recorded pace (x --speed),
//     each box from its own point of the recording. Each event is stamped when it is published,
//     so its latency is publish -> store -> MQTT -> broker -> subscriber. Reports events/s end to
//     end, delivery latency p50/p99, memory per box (this process's VmRSS growth / N) and the
//     broker's CPU share.
//   actiond-bench fleet --cameras N [--seconds 60] [--warmup 5] [--recording FILE.rgbd] [--json FILE]
//     N real daemons (`actiond` beside this program, one process per camera as
//     systemd/actiond@.service runs them) on the recording paced at 30 frames/s and looped, each
//     dropping the frames its pipeline is not ready for (source.drop_when_behind, as a live
//     camera), publishing to the broker. After --warmup s (model loading, the first frames), for
//     --seconds s (from each daemon's /api/v1/metrics), per camera: frames, dropped frames, frame
//     latency p99 (capture to processed, the daemon's summary), event latency p99 (event time ->
//     subscriber: event times are when things happened, so this includes the recognition's
//     decision delay) and memory (VmHWM); and the broker's CPU share.
// The default recording: the 3-person 15 s QVGA scene of the end-to-end tests (seed 7), made once
// with actiond-synth in the temp folder.
#include "actiond/app/config.hpp"
#include "actiond/app/model_locator.hpp"
#include "actiond/app/open_input.hpp"
#include "actiond/app/pipeline.hpp"
#include "actiond/core/clock.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/frame.hpp"
#include "actiond/core/log.hpp"
#include "actiond/recognition/action_model.hpp"
#include "actiond/service/mqtt_publisher.hpp"
#include "actiond/service/server.hpp"
#include "bench/bench_daemon.hpp"
#include "bench/bench_util.hpp"
#include "common/subcommands.hpp"

#include <mosquitto.h>
#include <nlohmann/json.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

namespace {

using namespace actiond;
namespace fs = std::filesystem;

int fleet_free_port() {
  int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(s);
  return ntohs(a.sin_port);
}

bool fleet_connectable(int port) {
  int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(uint16_t(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool ok = ::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  ::close(s);
  return ok;
}

pid_t spawn(const std::vector<std::string>& argv, const std::string& out, const std::string& err) {
  std::fflush(stdout);  // else the child would print what this process buffered
  pid_t pid = ::fork();
  if (pid == 0) {
    std::freopen(out.c_str(), "w", stdout);
    std::freopen(err.c_str(), "w", stderr);
    std::vector<char*> a;
    for (auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    ::execvp(a[0], a.data());
    std::_Exit(127);
  }
  return pid;
}

// utime + stime of a process, seconds.
double process_cpu_s(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(long(pid)) + "/stat");
  std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const size_t close = s.rfind(')');
  if (close == std::string::npos) return 0;
  std::istringstream rest(s.substr(close + 2));
  std::string field;
  double ut = 0, st = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) ut = std::atof(field.c_str());
    if (i == 15) st = std::atof(field.c_str());
  }
  return (ut + st) / double(sysconf(_SC_CLK_TCK));
}

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

// The value of a counter in a daemon's /api/v1/metrics (loopback), or -1.
double metric_value(int port, const std::string& name) {
  return bench::prometheus_sample(bench::http_get(port, "/api/v1/metrics").second, name);
}

// The broker: mosquitto on a free loopback port, run as this user, no persistence.
struct Broker {
  pid_t pid = -1;
  int port = 0;
  Broker(const fs::path& dir) {
    port = fleet_free_port();
    const std::string conf = (dir / "mosquitto.conf").string();
    std::ofstream(conf) << "listener " << port
                        << " 127.0.0.1\nallow_anonymous true\nmax_queued_messages 100000\n"
                        << "user " << (std::getenv("USER") ? std::getenv("USER") : "root") << "\n";
    pid =
        spawn({"mosquitto", "-c", conf}, (dir / "mosquitto.out").string(), (dir / "mosquitto.log").string());
    for (int i = 0; i < 100 && !fleet_connectable(port); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (!fleet_connectable(port))
      throw InputError("fleet: mosquitto did not start (is the mosquitto package installed?)");
  }
  ~Broker() {
    ::kill(pid, SIGTERM);
    ::waitpid(pid, nullptr, 0);
  }
};

// Subscribes to <prefix>/+/events and records, per message, the camera, event id and latency.
struct Subscriber {
  struct Seen {
    std::string name;
    uint64_t id;
    double latency_s;
  };
  std::mutex mu;
  std::vector<Seen> seen;
  mosquitto* m = nullptr;

  explicit Subscriber(int port) {
    m = mosquitto_new("actiond-bench-fleet", true, this);
    mosquitto_message_callback_set(m, [](mosquitto*, void* obj, const mosquitto_message* msg) {
      const double now = wall_seconds();
      auto* self = static_cast<Subscriber*>(obj);
      try {
        auto j = nlohmann::json::parse(
            std::string(static_cast<const char*>(msg->payload), size_t(msg->payloadlen)));
        const double t =
            j["end_time"].is_null() ? j["start_time"].get<double>() : j["end_time"].get<double>();
        std::lock_guard lock(self->mu);
        self->seen.push_back({j["name"].get<std::string>(), j["id"].get<uint64_t>(), now - t});
      } catch (const std::exception&) {
      }
    });
    mosquitto_connect_callback_set(m, [](mosquitto* mq, void*, int rc) {
      if (rc == 0) mosquitto_subscribe(mq, nullptr, "actiond/+/events", 1);
    });
    if (mosquitto_connect(m, "127.0.0.1", port, 30) != MOSQ_ERR_SUCCESS)
      throw InputError("fleet: cannot subscribe");
    mosquitto_loop_start(m);
  }
  ~Subscriber() {
    mosquitto_disconnect(m);
    mosquitto_loop_stop(m, true);
    mosquitto_destroy(m);
  }
  std::vector<Seen> snapshot() {
    std::lock_guard lock(mu);
    return seen;
  }
};

// What the pipeline made of the recording: events and people, times from the first frame.
struct Trace {
  struct TimedEvent {
    double t;
    service::Event e;
  };
  struct TimedTracks {
    double t;
    std::vector<service::TrackSnapshot> tracks;
  };
  std::vector<TimedEvent> events;
  std::vector<TimedTracks> tracks;  // every 250 ms
  double length = 0;
  std::vector<std::string> actions;
};

Trace record_trace(const std::string& recording) {
  app::Config config;
  io::SourceOptions so;
  so.paced = false;
  auto source = app::open_input(recording, so);
  const app::LocatedModel located = app::load_located_model(config.general.model, config.recognition);
  app::Pipeline pipeline(config, source->intrinsics(), located.model, 0.0);
  Trace tr;
  if (located.model) tr.actions = located.model->classes;
  Frame f;
  double next_tracks = 0;
  while (source->next(f) == io::ReadStatus::Frame) {
    pipeline.process(f);
    const double t = pipeline.stream_time();
    for (const auto& e : pipeline.events()) tr.events.push_back({t, e});
    if (t >= next_tracks) {
      Trace::TimedTracks tt{t, {}};
      for (const auto& p : pipeline.people()) {
        service::TrackSnapshot s;
        s.id = p.track;
        s.position = p.position;
        s.velocity = p.velocity;
        s.box_min = p.box_min;
        s.box_max = p.box_max;
        s.action = p.action;
        s.confidence = p.confidence;
        s.since = p.since;
        s.first_seen = p.first_seen;
        tt.tracks.push_back(std::move(s));
      }
      tr.tracks.push_back(std::move(tt));
      next_tracks = t + 0.25;
    }
    tr.length = t;
  }
  pipeline.finish();
  for (const auto& e : pipeline.events()) tr.events.push_back({tr.length, e});
  tr.length += 1.0;  // a second of quiet before the replay loops
  return tr;
}

std::string default_recording(const fs::path& self_dir) {
  const fs::path dir = fs::temp_directory_path() / "actiond-bench-fleet";
  const fs::path rec = dir / "scene-p3-15s-seed7-qvga.rgbd";
  if (fs::exists(rec)) return rec.string();
  fs::create_directories(dir);
  const std::string part = rec.string() + ".partial";
  const std::string cmd = (self_dir / "actiond-synth").string() +
                          " scene --people 3 --seconds 15 --seed 7 --size 320x240 --no-flow-truth --out " +
                          part + " >/dev/null";
  if (std::system(cmd.c_str()) != 0) throw InputError("fleet: " + cmd + " failed");
  fs::rename(part, rec);
  return rec.string();
}

struct Latencies {
  size_t unique = 0, duplicates = 0;
  std::vector<double> values;
};

Latencies summarise(const std::vector<Subscriber::Seen>& seen) {
  Latencies l;
  std::set<std::pair<std::string, uint64_t>> ids;
  for (const auto& s : seen) {
    if (!ids.insert({s.name, s.id}).second) {
      ++l.duplicates;
      continue;
    }
    l.values.push_back(s.latency_s);
  }
  l.unique = ids.size();
  return l;
}

// One camera box of --boxes: the daemon's service side, replaying the trace from its own point.
struct Box {
  std::unique_ptr<service::Server> server;
  std::unique_ptr<service::MqttPublisher> mqtt;
  std::string name;
  double phase;  // seconds into the trace at the start
  size_t next_event = 0, next_tracks = 0;
  double loop_start = 0;  // wall time the current pass of the trace began

  // Publishes what is due by `now` (the trace loops); returns when the next is due.
  double play(const Trace& trace, double now, double speed, uint64_t& published);
};

std::vector<Box> open_boxes(int n, const fs::path& dir, int broker_port, const Trace& trace) {
  std::vector<Box> boxes(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    Box& b = boxes[size_t(i)];
    char name[32];
    std::snprintf(name, sizeof name, "box-%03d", i);
    b.name = name;
    service::ServiceParams sp;
    sp.listen = "127.0.0.1:0";
    sp.store_path = (dir / (b.name + ".db")).string();
    b.server = std::make_unique<service::Server>(sp);
    b.server->start();
    service::MqttParams mp;
    mp.enabled = true;
    mp.port = broker_port;
    b.mqtt = std::make_unique<service::MqttPublisher>(mp, b.name, sp.store_path, trace.actions);
    b.mqtt->start();
    b.phase = trace.length * double(i) / double(n);
  }
  return boxes;
}

double Box::play(const Trace& trace, double now, double speed, uint64_t& published) {
  const double pass = trace.length / speed;
  for (;;) {
    if (next_event >= trace.events.size() && next_tracks >= trace.tracks.size()) {
      loop_start += pass;
      next_event = next_tracks = 0;
    }
    const double te =
        next_event < trace.events.size() ? loop_start + trace.events[next_event].t / speed : 1e300;
    const double tt =
        next_tracks < trace.tracks.size() ? loop_start + trace.tracks[next_tracks].t / speed : 1e300;
    const double due = std::min(te, tt);
    if (due > now) return due;
    if (te <= tt) {
      service::Event e = trace.events[next_event++].e;
      // Stamped now: the latency measured is the delivery's alone.
      const double d = e.duration().value_or(0.0);
      if (e.end_time)
        e.end_time = now, e.start_time = now - d;
      else
        e.start_time = now;
      if (uint64_t id = server->publish(e)) {
        mqtt->notify(id);
        ++published;
      }
    } else {
      auto tracks = trace.tracks[next_tracks++].tracks;
      mqtt->update_tracks(tracks, now);
      server->update_tracks(std::move(tracks));
    }
  }
}

// One replay thread for every box from wall time t0 for `seconds`: each box's next due event or
// tracks update, in time order. Returns the events published; `rss_peak` is sampled every second.
uint64_t replay(std::vector<Box>& boxes, const Trace& trace, double t0, double seconds, double speed,
                long& rss_peak) {
  std::this_thread::sleep_until(std::chrono::system_clock::time_point(
      std::chrono::duration_cast<std::chrono::system_clock::duration>(std::chrono::duration<double>(t0))));
  uint64_t published = 0;
  double last_rss = 0;
  while (true) {
    const double now = wall_seconds();
    if (now >= t0 + seconds) break;
    double next_due = now + 0.05;
    for (auto& b : boxes) next_due = std::min(next_due, b.play(trace, now, speed, published));
    if (now - last_rss > 1.0) rss_peak = std::max(rss_peak, bench::vm_rss_kb()), last_rss = now;
    std::this_thread::sleep_for(std::chrono::duration<double>(std::max(0.0, next_due - wall_seconds())));
  }
  return published;
}

struct BoxFigures {
  int n = 0;
  double seconds = 0, speed = 0;
  uint64_t published = 0, acked = 0, states = 0;
  Latencies l;
  double per_box_kb = 0, broker_cpu = 0, bench_cpu = 0;
};

void report_boxes(const BoxFigures& f, const std::string& json_out) {
  const Latencies& l = f.l;
  const double seconds = f.seconds;
  std::printf(
      "fleet --boxes %d: %llu events published, %zu received (%zu duplicates), %llu acknowledged by the "
      "broker\n",
      f.n, (unsigned long long)f.published, l.unique, l.duplicates, (unsigned long long)f.acked);
  std::printf("  events/s end to end %.1f; delivery latency p50 %.1f ms, p99 %.1f ms, max %.1f ms\n",
              double(l.unique) / seconds, 1e3 * bench::percentile(l.values, 0.5),
              1e3 * bench::percentile(l.values, 0.99), 1e3 * bench::percentile(l.values, 1.0));
  std::printf("  the broker also carried %.1f retained state messages/s (tracks, counts, availability)\n",
              double(f.states) / seconds);
  std::printf("  memory per box %.0f kB (service + store + MQTT client; the bench's VmRSS growth / %d)\n",
              f.per_box_kb, f.n);
  std::printf(
      "  broker CPU %.1f %% of one core (%.2f s in %.0f s); the bench (boxes + subscriber) %.1f %%; load "
      "%s\n",
      100.0 * f.broker_cpu / seconds, f.broker_cpu, seconds, 100.0 * f.bench_cpu / seconds,
      load_average().c_str());
  if (json_out.empty()) return;
  nlohmann::json j = {{"mode", "boxes"},
                      {"boxes", f.n},
                      {"seconds", seconds},
                      {"speed", f.speed},
                      {"published", f.published},
                      {"received", l.unique},
                      {"duplicates", l.duplicates},
                      {"events_per_s", double(l.unique) / seconds},
                      {"latency_p50_ms", 1e3 * bench::percentile(l.values, 0.5)},
                      {"latency_p99_ms", 1e3 * bench::percentile(l.values, 0.99)},
                      {"memory_per_box_kb", f.per_box_kb},
                      {"state_messages_per_s", double(f.states) / seconds},
                      {"broker_cpu_percent_of_core", 100.0 * f.broker_cpu / seconds},
                      {"bench_cpu_percent_of_core", 100.0 * f.bench_cpu / seconds},
                      {"load", load_average()}};
  std::ofstream(json_out) << j.dump(2) << "\n";
}

int run_boxes(int n, double seconds, double speed, const std::string& recording,
              const std::string& json_out) {
  const fs::path dir =
      fs::temp_directory_path() / ("actiond-bench-fleet-" + std::to_string(long(::getpid())));
  fs::create_directories(dir);
  std::printf("fleet: recording the trace of %s ...\n", recording.c_str());
  std::fflush(stdout);
  const Trace trace = record_trace(recording);
  std::printf(
      "fleet: trace of %.1f s: %zu events, %zu tracks updates; %d boxes, %.0f s, speed x%g, load %s\n",
      trace.length, trace.events.size(), trace.tracks.size(), n, seconds, speed, load_average().c_str());
  Broker broker(dir);
  Subscriber sub(broker.port);
  const long rss0 = bench::vm_rss_kb();
  std::vector<Box> boxes = open_boxes(n, dir, broker.port, trace);
  const double t0 = wall_seconds() + 1.0;  // a second for the connections
  for (auto& b : boxes) {
    b.loop_start = t0 - b.phase / speed;
    while (b.next_event < trace.events.size() && trace.events[b.next_event].t < b.phase) ++b.next_event;
    while (b.next_tracks < trace.tracks.size() && trace.tracks[b.next_tracks].t < b.phase) ++b.next_tracks;
  }
  BoxFigures f;
  f.n = n, f.seconds = seconds, f.speed = speed;
  const double cpu0 = process_cpu_s(broker.pid), bench_cpu0 = process_cpu_s(::getpid());
  long rss_peak = 0;
  f.published = replay(boxes, trace, t0, seconds, speed, rss_peak);
  f.broker_cpu = process_cpu_s(broker.pid) - cpu0;
  f.bench_cpu = process_cpu_s(::getpid()) - bench_cpu0;
  rss_peak = std::max(rss_peak, bench::vm_rss_kb());
  for (auto& b : boxes) b.server->stop(std::chrono::seconds(2)), b.mqtt->stop(std::chrono::seconds(5));
  // Whatever is still on its way to the subscriber.
  for (int i = 0; i < 50 && summarise(sub.snapshot()).unique < f.published; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  f.l = summarise(sub.snapshot());
  f.per_box_kb = double(rss_peak - rss0) / double(n);
  for (auto& b : boxes)
    f.acked += b.mqtt->counters().events_acked, f.states += b.mqtt->counters().state_messages;
  boxes.clear();
  std::error_code ec;
  fs::remove_all(dir, ec);
  report_boxes(f, json_out);
  return f.l.unique == f.published ? 0 : 1;
}

// One camera of --cameras: a real daemon, and its counters when the measured window began.
struct Camera {
  std::string name;
  pid_t pid;
  std::string out;
  int port;
  double frames0 = -1, dropped0 = -1;
};

std::vector<Camera> start_cameras(int n, const fs::path& dir, const std::string& recording,
                                  const fs::path& self_dir, int broker_port) {
  std::vector<Camera> cams;
  for (int i = 0; i < n; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "cam-%02d", i);
    const std::string conf = (dir / (std::string(name) + ".toml")).string();
    const int port = fleet_free_port();
    std::ofstream(conf) << "name = \"" << name << "\"\ninput = \"" << recording
                        << "\"\nlog_level = \"warn\"\n"
                        << "[source]\npaced = true\nloop = true\ndrop_when_behind = true\n"
                        << "[service]\nlisten = \"127.0.0.1:" << port << "\"\n[service.store]\npath = \""
                        << (dir / (std::string(name) + ".db")).string() << "\"\n"
                        << "[mqtt]\nenabled = true\nport = " << broker_port << "\n";
    const std::string out = (dir / (std::string(name) + ".out")).string();
    cams.push_back(
        {name, spawn({(self_dir / "actiond").string(), "--config", conf}, out, out + ".err"), out, port});
  }
  return cams;
}

// What a camera's daemon did in the window, and how it ended.
struct CameraResult {
  double frames = 0, dropped = 0;  // in the window
  long hwm_kb = 0;
  int status = 0;
};

// The daemon's summary line (null when it has none).
nlohmann::json summary_of(const Camera& c) {
  nlohmann::json summary;
  std::ifstream f(c.out);
  for (std::string line; std::getline(f, line);)
    if (line.find("\"summary\"") != std::string::npos) summary = nlohmann::json::parse(line);
  return summary;
}

// A daemon that did not end with its summary is a failure of the run, not a row to skip: say how
// it ended and keep its files for a look.
void print_failed_camera(const Camera& c, int status) {
  std::string last;
  std::ifstream err(c.out + ".err");
  for (std::string line; std::getline(err, line);) last = line;
  std::printf("  %-7s no summary line: %s %d; last of %s.err: %s\n", c.name.c_str(),
              WIFSIGNALED(status) ? "killed by signal" : "exit status",
              WIFSIGNALED(status) ? WTERMSIG(status) : WEXITSTATUS(status), c.out.c_str(), last.c_str());
}

// Prints the camera's row and returns it (null: the camera failed).
nlohmann::json camera_row(const Camera& c, const CameraResult& r, double seconds,
                          const std::vector<Subscriber::Seen>& seen) {
  const nlohmann::json summary = summary_of(c);
  std::vector<Subscriber::Seen> mine;
  for (const auto& s : seen)
    if (s.name == c.name) mine.push_back(s);
  const Latencies l = summarise(mine);
  if (summary.is_null()) {
    print_failed_camera(c, r.status);
    return nullptr;
  }
  const uint64_t dropped = uint64_t(std::max(0.0, r.dropped));
  std::printf("  %-7s %8.0f %8llu %10.1f %10.0f %14.1f %14.1f %10.1f\n", c.name.c_str(), r.frames,
              (unsigned long long)dropped, r.frames / seconds, c.dropped0,
              1e3 * summary.value("frame_latency_p99_s", 0.0), 1e3 * bench::percentile(l.values, 0.99),
              double(r.hwm_kb) / 1024.0);
  return {{"camera", c.name},
          {"frames", r.frames},
          {"dropped_frames", dropped},
          {"warmup_dropped_frames", c.dropped0},
          {"frame_latency_p50_ms", 1e3 * summary.value("frame_latency_p50_s", 0.0)},
          {"frame_latency_p99_ms", 1e3 * summary.value("frame_latency_p99_s", 0.0)},
          {"events", l.unique},
          {"event_latency_p99_ms", 1e3 * bench::percentile(l.values, 0.99)},
          {"vm_hwm_kb", r.hwm_kb}};
}

int run_cameras(int n, double seconds, double warmup, const std::string& recording, const fs::path& self_dir,
                const std::string& json_out) {
  const fs::path dir =
      fs::temp_directory_path() / ("actiond-bench-fleet-" + std::to_string(long(::getpid())));
  fs::create_directories(dir);
  std::printf("fleet --cameras %d: %.0f s of %s paced at its rate, looped; load %s\n", n, seconds,
              recording.c_str(), load_average().c_str());
  std::fflush(stdout);
  Broker broker(dir);
  Subscriber sub(broker.port);
  std::vector<Camera> cams = start_cameras(n, dir, recording, self_dir, broker.port);
  // The window measured starts after `warmup` s: model loading and the pipeline's first frames
  // (buffers growing to the scene's size) are not what a camera does all day.
  std::this_thread::sleep_for(std::chrono::duration<double>(warmup));
  for (auto& c : cams)
    c.frames0 = metric_value(c.port, "actiond_frames_total"),
    c.dropped0 = metric_value(c.port, "actiond_dropped_frames_total");
  const double cpu0 = process_cpu_s(broker.pid);
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  const double broker_cpu = process_cpu_s(broker.pid) - cpu0;
  std::vector<CameraResult> results(cams.size());
  for (size_t i = 0; i < cams.size(); ++i) {
    results[i].frames = metric_value(cams[i].port, "actiond_frames_total") - cams[i].frames0;
    results[i].dropped = metric_value(cams[i].port, "actiond_dropped_frames_total") - cams[i].dropped0;
  }
  for (size_t i = 0; i < cams.size(); ++i)
    results[i].hwm_kb = bench::vm_hwm_kb(cams[i].pid), ::kill(cams[i].pid, SIGTERM);
  for (size_t i = 0; i < cams.size(); ++i) ::waitpid(cams[i].pid, &results[i].status, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto seen = sub.snapshot();
  nlohmann::json rows = nlohmann::json::array();
  uint64_t total_dropped = 0;
  int failed = 0;
  std::printf("  %-7s %8s %8s %10s %10s %14s %14s %10s\n", "camera", "frames", "dropped", "fps",
              "warm-up drops", "frame p99 ms", "event p99 ms", "VmHWM MB");
  for (size_t i = 0; i < cams.size(); ++i) {
    nlohmann::json row = camera_row(cams[i], results[i], seconds, seen);
    if (row.is_null()) {
      ++failed;
      continue;
    }
    total_dropped += row["dropped_frames"].get<uint64_t>();
    rows.push_back(std::move(row));
  }
  std::printf("  dropped frames in all: %llu; broker CPU %.1f %% of one core; load %s\n",
              (unsigned long long)total_dropped, 100.0 * broker_cpu / seconds, load_average().c_str());
  if (!json_out.empty())
    std::ofstream(json_out) << nlohmann::json{{"mode", "cameras"},
                                              {"cameras", n},
                                              {"seconds", seconds},
                                              {"dropped_frames", total_dropped},
                                              {"failed_cameras", failed},
                                              {"broker_cpu_percent_of_core", 100.0 * broker_cpu / seconds},
                                              {"per_camera", rows},
                                              {"load", load_average()}}
                                   .dump(2)
                            << "\n";
  if (failed > 0) {
    std::printf("  %d camera(s) failed; their files are kept in %s\n", failed, dir.c_str());
    return 1;
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  return total_dropped == 0 ? 0 : 1;
}

struct FleetArgs {
  int boxes = 0, cameras = 0;
  double seconds = 0, speed = 1.0, warmup = 5.0;
  std::string recording, json_out;
};

int bench_fleet(const FleetArgs& a) {
  const int boxes = a.boxes, cameras = a.cameras;
  const double seconds = a.seconds, speed = a.speed, warmup = a.warmup;
  std::string recording = a.recording;
  const std::string& json_out = a.json_out;
  if ((boxes > 0) == (cameras > 0)) throw InputError("fleet: give --boxes N or --cameras N");
  std::error_code ec;
  const fs::path self_dir = fs::read_symlink("/proc/self/exe", ec).parent_path();
  if (recording.empty()) recording = default_recording(self_dir);
  log::set_level("warn");
  if (boxes > 0) return run_boxes(boxes, seconds > 0 ? seconds : 30.0, speed, recording, json_out);
  return run_cameras(cameras, seconds > 0 ? seconds : 60.0, warmup, recording, self_dir, json_out);
}

void add_fleet_options(CLI::App& sub, FleetArgs& a) {
  using actiond::tools::at_least;
  sub.add_option("--boxes", a.boxes, "N camera boxes (the service side) in this process")->check(at_least(0));
  sub.add_option("--cameras", a.cameras, "N real daemons, one process each")->check(at_least(0));
  sub.add_option("--seconds", a.seconds, "measured seconds (default 30 with --boxes, 60 with --cameras)")
      ->check(at_least(0.0));
  sub.add_option("--speed", a.speed, "--boxes: replay pace, x the recorded one (default 1)");
  sub.add_option("--warmup", a.warmup, "--cameras: seconds before measuring (default 5)")
      ->check(at_least(0.0));
  sub.add_option("--recording", a.recording, "FILE.rgbd (default: the end-to-end tests' scene)");
  sub.add_option("--json", a.json_out, "also write the figures as JSON");
}

actiond::tools::Register fleet_reg("fleet",
                                   "many cameras through one local mosquitto: --boxes N | --cameras N",
                                   actiond::tools::options_then(add_fleet_options, bench_fleet));

}  // namespace
