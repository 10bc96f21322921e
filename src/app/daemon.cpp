#include "actiond/app/daemon.hpp"

#include "actiond/app/background_file.hpp"
#include "actiond/app/frame_picture_source.hpp"
#include "actiond/app/frame_queue.hpp"
#include "actiond/app/latency_histogram.hpp"
#include "actiond/app/model_locator.hpp"
#include "actiond/app/open_input.hpp"
#include "actiond/app/pipeline.hpp"
#include "actiond/core/clock.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/io/source_uri.hpp"
#include "actiond/recognition/action_model.hpp"
#include "actiond/service/camera_name.hpp"
#include "actiond/recognition/action_recognizer.hpp"
#include "actiond/sim/synth_source.hpp"
#include "actiond/service/event_json.hpp"
#include "actiond/service/mqtt_publisher.hpp"
#include "actiond/service/server.hpp"
#include "actiond/service/systemd_notify.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <deque>
#include <filesystem>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <set>
#include <thread>

namespace actiond::app {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<bool> g_reload{false};

extern "C" void on_stop_signal(int) { g_stop = true; }
extern "C" void on_reload_signal(int) { g_reload = true; }

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  sa.sa_handler = on_reload_signal;
  sigaction(SIGHUP, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);  // a closed stdout or socket is an error to handle, not a death
}

// One JSON line on stdout, flushed, so that a pipe reader sees events as they happen.
void print_line(const nlohmann::json& j) {
  std::string s = j.dump();
  s += '\n';
  std::fwrite(s.data(), 1, s.size(), stdout);
  std::fflush(stdout);
}

nlohmann::json frame_line(uint64_t index, double t, const std::vector<PersonReport>& people) {
  nlohmann::json ps = nlohmann::json::array();
  for (auto& p : people) {
    ps.push_back({{"track", p.track},
                  {"position", {p.position.x(), p.position.y(), p.position.z()}},
                  {"height", p.height},
                  {"box", {p.box.x(), p.box.y(), p.box.z()}},
                  {"action", p.action.empty() ? nlohmann::json(nullptr) : nlohmann::json(p.action)},
                  {"confidence", p.confidence}});
  }
  return {{"type", "frame"}, {"frame", index}, {"t", t}, {"people", ps}};
}

service::TrackSnapshot snapshot(const PersonReport& p, uint64_t track_offset) {
  service::TrackSnapshot s;
  s.id = p.track + track_offset;
  s.position = p.position;
  s.velocity = p.velocity;
  s.box_min = p.box_min;
  s.box_max = p.box_max;
  s.action = p.action;
  s.confidence = p.confidence;
  s.since = p.since;
  s.first_seen = p.first_seen;
  return s;
}

// What a SIGHUP can change without a restart: the log level. Everything else is reported.
void reload(const RunOptions& options, Config& current, service::Server* server) {
  auto logger = log::get("app");
  if (options.config_path.empty()) {
    logger->warn("SIGHUP: no --config file to reload");
    return;
  }
  service::sd_notify("RELOADING=1");
  try {
    Config fresh = effective_config(options);  // the command line's overrides hold across reloads
    auto before = make_option_table(current).values();
    auto after = make_option_table(fresh).values();
    for (size_t i = 0; i < before.size(); ++i) {
      if (before[i] == after[i]) continue;
      if (before[i].first == "log_level") {
        log::set_level(fresh.general.log_level);
        logger->info("SIGHUP: log_level is now {}", fresh.general.log_level);
      } else {
        logger->warn("SIGHUP: {} changed ({} -> {}); it takes effect after a restart", before[i].first,
                     before[i].second, after[i].second);
      }
    }
    current.general.log_level = fresh.general.log_level;
    if (server) server->update_config_values(make_option_table(current).values());
  } catch (const InputError& e) {
    logger->error("SIGHUP: {}; keeping the running configuration", e.what());
  }
  service::sd_notify("READY=1");
}

// Frames per second over the last `window_s` of wall time (0 when none came in it).
class RateMeter {
 public:
  explicit RateMeter(double window_s) : window_ns_(int64_t(window_s * 1e9)) {}
  void add(int64_t now_ns) {
    if (first_ns_ == 0) first_ns_ = now_ns;
    times_.push_back(now_ns);
    trim(now_ns);
  }
  double rate(int64_t now_ns) {
    trim(now_ns);
    if (times_.empty()) return 0.0;
    // Over the window, or over the time since the first frame while the run is younger.
    const double span = double(std::min(window_ns_, now_ns - first_ns_)) * 1e-9;
    return span > 0.05 ? double(times_.size()) / span : 0.0;
  }

 private:
  void trim(int64_t now_ns) {
    while (!times_.empty() && times_.front() <= now_ns - window_ns_) times_.pop_front();
  }
  int64_t window_ns_;
  int64_t first_ns_ = 0;
  std::deque<int64_t> times_;
};

// Per stage latency histograms (Prometheus buckets, seconds).
struct StageHistograms {
  static constexpr double bounds[] = {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5};
  std::vector<std::pair<std::string, service::StatusSnapshot::Histogram>> h;
  StageHistograms() {
    for (const char* name : {"perception", "tracking", "flow", "recognition", "total"}) {
      service::StatusSnapshot::Histogram x;
      x.bounds.assign(std::begin(bounds), std::end(bounds));
      x.counts.assign(x.bounds.size() + 1, 0);
      h.emplace_back(name, std::move(x));
    }
  }
  void add(const StageTimes& t) {
    const double v[] = {t.perception, t.tracking, t.flow, t.recognition, t.total};
    for (size_t i = 0; i < h.size(); ++i) {
      auto& x = h[i].second;
      const size_t b = size_t(std::lower_bound(x.bounds.begin(), x.bounds.end(), v[i]) - x.bounds.begin());
      ++x.counts[b];
      x.sum += v[i];
      ++x.count;
    }
  }
};

}  // namespace

void request_daemon_stop() { g_stop = true; }

std::vector<std::string> action_names(const Config& config, const recognition::ActionModel* model) {
  if (model) return model->classes;
  return recognition::ActionRecognizer(config.recognition, nullptr).labels();  // the global cues' labels
}

void check_webhook_actions(const service::ServiceParams& p, const std::vector<std::string>& names) {
  for (const auto& w : p.webhooks)
    for (const auto& a : w.actions)
      if (std::find(names.begin(), names.end(), a) == names.end()) {
        std::string list;
        for (const auto& n : names)
          if (n != "transition") list += (list.empty() ? "" : ", ") + n;
        throw InputError("webhook '" + w.queue_name() + "': actions: '" + a +
                         "' is not an action the model knows (" + list + ")");
      }
}

std::vector<std::string> check_startup(const Config& config) {
  std::vector<std::string> problems;
  auto attempt = [&](auto&& f) {
    try {
      f();
    } catch (const std::exception& e) {
      problems.push_back(e.what());
    }
  };
  std::shared_ptr<const recognition::ActionModel> model;
  bool model_ok = false;
  attempt([&] {
    model = load_located_model(config.general.model, config.recognition).model;
    model_ok = true;
  });
  attempt([&] {
    const io::SourceUri uri = io::parse_source_uri(config.general.input);
    if (uri.scheme == "synth") {
      sim::SynthSource::check_options(uri.options);
    } else if (uri.scheme != "openni") {
      std::error_code ec;
      if (!std::filesystem::exists(uri.target, ec))
        throw InputError("input '" + config.general.input + "': " + uri.target + " does not exist");
    }
  });
  attempt([&] { service::resolve_camera_name(config.general.name); });
  if (config.service.enabled) attempt([&] { service::check_service_params(config.service); });
  if (model_ok) attempt([&] { check_webhook_actions(config.service, action_names(config, model.get())); });
  return problems;
}

Config effective_config(const RunOptions& options) {
  Config c = options.config_path.empty() ? Config{} : load_config(options.config_path);
  OptionTable table = make_option_table(c);
  for (const auto& s : options.overrides) table.load_override(s);
  if (!options.input.empty()) c.general.input = options.input;
  if (!options.model.empty()) c.general.model = options.model;
  if (!options.log_level.empty()) table.load_override("log_level=" + options.log_level);  // checked like the file's
  return c;
}

int run_daemon(Config config, const RunOptions& options) {
  auto logger = log::get("app");
  install_signal_handlers();
  g_stop = false;
  const std::string camera_name = service::resolve_camera_name(config.general.name);
  config.service.name = camera_name;  // in every API answer, event and metric

  // The model first: a box without one refuses to start before it opens the camera.
  const LocatedModel located = load_located_model(config.general.model, config.recognition);
  const std::string& model_path = located.path;
  const std::shared_ptr<const recognition::ActionModel>& model = located.model;
  if (!model)
    logger->warn("model = \"none\": no action model, only the global cues label actions");
  else
    logger->info("model: {} ({} classes)", model_path, model->classes.size());

  io::SourceOptions source_options = config.source;
  if (options.fast) source_options.paced = false;
  std::unique_ptr<io::FrameSource> source = open_input(config.general.input, source_options);
  logger->info("input: {}", source->describe());

  const double time_base = wall_seconds();
  PipelineOptions pipeline_options;
  pipeline_options.use_masks = options.use_masks;
  Pipeline pipeline(config, source->intrinsics(), model, time_base, pipeline_options);

  // The learned empty room, kept across restarts (not with --masks: people there are not
  // detected, so nothing keeps them out of it).
  const std::string background_path =
      config.perception.background.enabled && !options.use_masks ? resolve_background_path(config.perception.background) : "";
  const std::string background_key = config.general.input;
  if (!background_path.empty()) {
    if (!std::filesystem::exists(background_path))
      logger->info("background: no {} yet, learning the room from scratch", background_path);
    else if (std::string why = load_background(background_path, pipeline.background(), background_key); !why.empty())
      logger->warn("background: {}; learning the room from scratch", why);
    else
      logger->info("background: restored from {}", background_path);
  }
  auto save_room = [&] {
    if (background_path.empty()) return;
    if (std::string why = save_background(background_path, pipeline.background(), background_key); !why.empty())
      logger->warn("background: {}", why);
  };
  int64_t last_background_save = monotonic_ns();

  check_webhook_actions(config.service, action_names(config, model.get()));
  std::unique_ptr<service::Server> server;
  uint64_t track_offset = 0;  // track ids continue above the store's: `?track=` never means two people
  if (!options.headless && config.service.enabled) {
    server = std::make_unique<service::Server>(config.service, make_option_table(config).values());
    server->set_model({model_path, model ? model->classes : std::vector<std::string>{}});
    server->start();
    logger->info("serving on {} (port {})", config.service.listen, server->port());
    const auto& prev = server->previous_run();
    track_offset = prev.max_track;
    // A killed run's open actions, then its open tracks, end where it was last heard of. (Two
    // passes, not std::stable_partition: its temporary buffer comes from the nothrow operator new,
    // which the allocation-counting tests do not replace.)
    for (const bool actions : {true, false})
      for (service::Event e : prev.open) {
        if ((e.type == service::EventType::action_started) != actions) continue;
        e.id = 0;
        e.type = e.type == service::EventType::track_new ? service::EventType::track_lost
                                                           : service::EventType::action_ended;
        e.end_time = std::max(e.start_time, prev.last_event_time);
        e.reason = "restart";
        e.id = server->publish(e);
        print_line(service::to_json(e));
      }
    if (!prev.open.empty())
      logger->warn("the last run ended without closing {} tracks and actions: closed now (reason \"restart\")",
                   prev.open.size());
  }
  // MQTT sends what the service committed: the store is its queue, so it needs the service.
  std::unique_ptr<service::MqttPublisher> mqtt;
  if (config.mqtt.enabled && !options.headless) {
    if (!server) throw InputError("mqtt.enabled needs service.enabled = true (the event store is the MQTT queue)");
    mqtt = std::make_unique<service::MqttPublisher>(config.mqtt, camera_name, service::resolve_store_path(config.service),
                                                    model ? model->classes : std::vector<std::string>{});
    mqtt->start();
  }

  // Capture thread: owns the source; never blocks the pipeline. It tells the pipeline thread when
  // the last frame arrived and whether the source failed since, which is what the status reports
  // (a stall is no frame for stall_timeout_s; an error of a live source is a reconnect).
  const bool like_live = source->is_live() || (source_options.paced && source_options.drop_when_behind);
  FrameQueue queue(4, /*wait_when_full=*/!like_live);
  std::atomic<bool> source_ended{false}, source_failed{false};
  std::atomic<int64_t> last_frame_ns{0};
  std::atomic<bool> error_since_frame{false};
  const bool live = source->is_live();
  // When each frame left the source (by index, in a ring longer than the queue): the summary's
  // frame latency is from there to the end of its processing, queueing included.
  std::array<std::atomic<int64_t>, 64> arrival_ns{};
  LatencyHistogram frame_latency;
  std::thread capture([&] {
    std::string last_error;
    while (!g_stop) {
      Frame f = queue.take_free();
      io::ReadStatus st = source->next(f);
      if (st == io::ReadStatus::Frame) {
        arrival_ns[f.index % arrival_ns.size()] = monotonic_ns();
        last_frame_ns = monotonic_ns();
        if (error_since_frame.exchange(false)) {
          logger->info("input: frames again");
          last_error.clear();
        }
        queue.push(std::move(f));
        continue;
      }
      queue.recycle(std::move(f));
      if (st == io::ReadStatus::Timeout) continue;
      if (st == io::ReadStatus::Error && live) {
        error_since_frame = true;
        if (std::string e = source->error(); e != last_error) {
          logger->warn("input: {}; reconnecting", e);
          last_error = e;
        }
        continue;  // the reconnecting source reopens it with backoff
      }
      if (st == io::ReadStatus::Error) {
        logger->error("input: {}", source->error());
        source_failed = true;
      }
      break;  // End, or an error in a recording
    }
    source_ended = true;
    queue.close();
  });

  service::sd_notify("READY=1\nSTATUS=processing " + source->describe());
  auto watchdog = service::sd_watchdog_interval();
  int64_t last_watchdog = monotonic_ns();
  int64_t last_status = 0;
  const int64_t started_ns = monotonic_ns();
  const int64_t stall_ns = int64_t(std::max(0.1, config.source.stall_timeout_s) * 1e9);
  double busy_s = 0;
  uint64_t frames = 0, events = 0, headless_ids = 0;
  bool finished = false;
  RateMeter rate(5.0);
  StageHistograms histograms;
  bool floor_known = false;
  double floor_height = 0, floor_tilt = 0;
  std::string logged_state;

  // The newest frame's picture (the web view's depth view, at most 5 a second) and the pictures
  // kept with action_started and alert events. Buffers reused: no allocation per frame.
  service::FramePicture picture;
  std::vector<uint32_t> picture_pixels;
  int64_t last_picture_ns = 0;

  // `frame_picture`: the picture of the frame the events happened at (null: none, e.g. at the end).
  auto emit = [&](const std::vector<service::Event>& evs, const service::FramePicture* frame_picture) {
    for (const auto& e : evs) {
      service::Event copy = e;
      copy.track += track_offset;
      if (server && frame_picture && service::keeps_snapshot(e.type))
        copy.snapshot_png = event_snapshot_png(*frame_picture, e.track);
      copy.id = server ? server->publish(copy) : ++headless_ids;  // headless: ids of this run
      if (mqtt) mqtt->notify(copy.id);
      ++events;
      nlohmann::json line = service::to_json(copy);
      line["name"] = camera_name;
      print_line(line);
    }
  };

  // What the input is doing now (also without frames: the status is refreshed on a timer).
  auto camera_state = [&](int64_t now) -> std::string {
    if (finished) return source_failed ? "failed" : "ended";
    const int64_t last = last_frame_ns;
    if (!live) return last ? "playing" : "starting";
    if (error_since_frame) return "reconnecting";
    if (last == 0) return now - started_ns > stall_ns ? "stalled" : "starting";
    return now - last > stall_ns ? "stalled" : "connected";
  };

  while (!g_stop) {
    if (g_reload.exchange(false)) reload(options, config, server.get());
    if (watchdog && monotonic_ns() - last_watchdog > watchdog->count() * 500) {
      service::sd_notify("WATCHDOG=1");  // the loop iterates at least every 100 ms: the heartbeat
      last_watchdog = monotonic_ns();
    }
    // Waits up to 100 ms, also once the input has ended (FrameQueue::pop never returns at once
    // on a closed queue), so the loop never spins.
    std::optional<Frame> frame = queue.pop(std::chrono::milliseconds(100));
    if (frame) {
      const int64_t t0 = monotonic_ns();
      pipeline.process(*frame);
      const int64_t t1 = monotonic_ns();
      busy_s += (t1 - t0) * 1e-9;
      frame_latency.add((t1 - arrival_ns[frame->index % arrival_ns.size()]) * 1e-9);
      ++frames;
      rate.add(t1);
      histograms.add(pipeline.times());
      double h, tilt;
      if (pipeline.floor_seen(h, tilt)) {
        if (!floor_known)
          logger->info("floor found: the camera is {:.2f} m above it, pitched down {:.1f} degrees", h, tilt);
        floor_known = true, floor_height = h, floor_tilt = tilt;
      }
      if (options.print_frames) print_line(frame_line(frame->index, pipeline.stream_time(), pipeline.people()));
      const bool snapshots = std::any_of(pipeline.events().begin(), pipeline.events().end(),
                                         [](const service::Event& e) { return service::keeps_snapshot(e.type); });
      const bool picture_due = monotonic_ns() - last_picture_ns >= 200'000'000;
      if (server && (snapshots || picture_due))
        fill_frame_picture(*frame, pipeline, time_base + pipeline.stream_time(), picture, picture_pixels);
      if (server && picture_due) {
        server->update_frame(picture);
        last_picture_ns = monotonic_ns();
      }
      emit(pipeline.events(), server && snapshots ? &picture : nullptr);
      queue.recycle(std::move(*frame));
      if (monotonic_ns() - last_background_save > int64_t(config.perception.background.save_interval_s * 1e9)) {
        save_room();
        last_background_save = monotonic_ns();
      }
    } else if (queue.closed_and_empty() && !finished) {
      pipeline.finish();  // the recording ended: close open actions and tracks
      emit(pipeline.events(), nullptr);
      finished = true;
      const std::string state = source_failed ? "failed" : "ended";
      logger->info("input {} after {} frames", state, frames);
      if (options.headless || options.exit_at_end) break;
      service::sd_notify("STATUS=input " + state + "; serving stored events");
    }
    const int64_t now = monotonic_ns();
    if (server && now - last_status > 250'000'000) {
      last_status = now;
      std::vector<service::TrackSnapshot> tracks;
      for (auto& p : pipeline.people()) tracks.push_back(snapshot(p, track_offset));
      if (mqtt) mqtt->update_tracks(tracks, wall_seconds());
      server->update_tracks(std::move(tracks));
      service::StatusSnapshot st;
      st.camera_state = camera_state(now);
      if (st.camera_state != logged_state) {
        if (st.camera_state == "stalled")
          logger->warn("input: no frame for {:.1f} s (stalled)", config.source.stall_timeout_s);
        logged_state = st.camera_state;
      }
      st.camera_ok = st.camera_state == "connected" || st.camera_state == "playing" || st.camera_state == "ended";
      st.source = config.general.input;
      st.model = model_path.empty() ? "none" : model_path;
      // Frames over the last 5 s of wall time; 0 as soon as the input stalls or ends.
      st.fps = st.camera_state == "connected" || st.camera_state == "playing" ? rate.rate(now) : 0.0;
      st.frames = frames;
      st.dropped_frames = queue.dropped();
      st.people = int(pipeline.people().size());
      const int64_t last = last_frame_ns;
      st.last_frame_age_s = last ? (now - last) * 1e-9 : -1.0;
      const auto& tm = pipeline.times();
      st.stage_latency_s = {{"perception", tm.perception}, {"tracking", tm.tracking}, {"flow", tm.flow},
                            {"recognition", tm.recognition}, {"total", tm.total}};
      st.stage_histograms = histograms.h;
      st.floor_found = floor_known;
      st.camera_height_m = floor_height;
      st.camera_tilt_deg = floor_tilt;
      if (mqtt) st.mqtt = mqtt->counters();
      server->update_status(std::move(st));
    }
  }

  service::sd_notify("STOPPING=1");
  g_stop = true;
  source->interrupt();
  queue.close();
  capture.join();
  if (!finished) {
    pipeline.finish();
    emit(pipeline.events(), nullptr);
  }
  save_room();
  if (server) server->stop(std::chrono::seconds(5));  // commits what is left, then MQTT sends it
  if (mqtt) mqtt->stop(std::chrono::seconds(2));
  const double wall_s = (monotonic_ns() - started_ns) * 1e-9;
  print_line({{"type", "summary"},
              {"frames", frames},
              {"people_seen", pipeline.people_seen()},
              {"events", events},
              {"dropped_frames", queue.dropped()},
              {"fps", busy_s > 0 ? frames / busy_s : 0.0},
              {"frame_latency_p50_s", frame_latency.quantile(0.50)},
              {"frame_latency_p99_s", frame_latency.quantile(0.99)},
              {"wall_seconds", wall_s},
              {"input_failed", bool(source_failed)}});
  return source_failed ? 1 : 0;
}

}  // namespace actiond::app
