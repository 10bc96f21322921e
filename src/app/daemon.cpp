#include "actiond/app/daemon.hpp"

#include "actiond/app/background_file.hpp"
#include "actiond/app/capture_thread.hpp"
#include "actiond/app/frame_picture_source.hpp"
#include "actiond/app/latency_histogram.hpp"
#include "actiond/app/model_locator.hpp"
#include "actiond/app/open_input.hpp"
#include "actiond/app/pipeline.hpp"
#include "actiond/app/rate_meter.hpp"
#include "actiond/app/stage_histograms.hpp"
#include "actiond/core/clock.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/io/source_uri.hpp"
#include "actiond/recognition/action_model.hpp"
#include "actiond/recognition/action_recognizer.hpp"
#include "actiond/service/camera_name.hpp"
#include "actiond/service/event_json.hpp"
#include "actiond/service/mqtt_publisher.hpp"
#include "actiond/service/server.hpp"
#include "actiond/service/systemd_notify.hpp"
#include "actiond/sim/synth_source.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <optional>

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
  if (!options.log_level.empty())
    table.load_override("log_level=" + options.log_level);  // checked like the file's
  return c;
}

namespace {

LocatedModel load_model(const Config& config) {
  LocatedModel located = load_located_model(config.general.model, config.recognition);
  auto logger = log::get("app");
  if (!located.model)
    logger->warn("model = \"none\": no action model, only the global cues label actions");
  else
    logger->info("model: {} ({} classes)", located.path, located.model->classes.size());
  return located;
}

std::unique_ptr<io::FrameSource> open_source(const std::string& input, const io::SourceOptions& options) {
  std::unique_ptr<io::FrameSource> source = open_input(input, options);
  log::get("app")->info("input: {}", source->describe());
  return source;
}

// The learned empty room, kept across restarts in a file (none: nothing is kept). Not with
// --masks: people there are not detected, so nothing keeps them out of it.
class RoomFile {
 public:
  RoomFile(const Config& config, bool use_masks, perception::BackgroundModel& model)
      : path_(config.perception.background.enabled && !use_masks
                  ? resolve_background_path(config.perception.background)
                  : ""),
        key_(config.general.input),
        model_(model) {
    auto logger = log::get("app");
    if (!path_.empty()) {
      if (!std::filesystem::exists(path_))
        logger->info("background: no {} yet, learning the room from scratch", path_);
      else if (std::string why = load_background(path_, model_, key_); !why.empty())
        logger->warn("background: {}; learning the room from scratch", why);
      else
        logger->info("background: restored from {}", path_);
    }
    last_save_ns_ = monotonic_ns();
  }
  void save() {
    if (path_.empty()) return;
    if (std::string why = save_background(path_, model_, key_); !why.empty())
      log::get("app")->warn("background: {}", why);
  }
  void save_when_due(double interval_s) {
    if (monotonic_ns() - last_save_ns_ <= int64_t(interval_s * 1e9)) return;
    save();
    last_save_ns_ = monotonic_ns();
  }

 private:
  const std::string path_, key_;  // key: the input the room was learned from
  perception::BackgroundModel& model_;
  int64_t last_save_ns_ = 0;
};

// One run of the daemon: the model, the input, the pipeline and the service, opened in that order
// by the constructor; the capture thread and the pipeline loop (start(), run()); the shutdown in
// its order (stop()).
class Daemon {
 public:
  Daemon(Config config, const RunOptions& options);
  // Starts the capture thread; the daemon is ready.
  void start();
  // The pipeline thread's loop, until SIGTERM/SIGINT, or the input's end when headless or with
  // --exit-at-end.
  void run();
  // The capture thread, what the pipeline still holds open, the room, the service (which commits
  // what is left), MQTT (which sends it), then the summary line. Returns the exit code.
  int stop();

 private:
  void open_service();
  void close_previous_run();
  void serve_signals();
  void process(Frame& frame);
  void note_floor();
  bool input_ended();
  void emit(const std::vector<service::Event>& events, const service::FramePicture* frame_picture);
  void publish_status(int64_t now);
  service::StatusSnapshot status(int64_t now);
  std::string camera_state(int64_t now) const;
  nlohmann::json summary() const;
  const recognition::ActionModel* model() const { return located_.model.get(); }
  std::vector<std::string> classes() const { return model() ? model()->classes : std::vector<std::string>{}; }

  const RunOptions& options_;
  Config config_;  // reload() changes its log level
  std::shared_ptr<spdlog::logger> logger_ = log::get("app");
  const std::string camera_name_ = config_.service.name;
  // The model first: a box without one refuses to start before it opens the camera.
  const LocatedModel located_ = load_model(config_);
  const io::SourceOptions source_options_;
  const std::unique_ptr<io::FrameSource> source_ = open_source(config_.general.input, source_options_);
  const double time_base_ = wall_seconds();
  Pipeline pipeline_;
  RoomFile room_;
  std::unique_ptr<service::Server> server_;
  uint64_t track_offset_ = 0;  // track ids continue above the store's: `?track=` never means two people
  // MQTT sends what the service committed: the store is its queue, so it needs the service.
  std::unique_ptr<service::MqttPublisher> mqtt_;
  CaptureThread capture_;

  // The pipeline loop's.
  const std::optional<std::chrono::microseconds> watchdog_ = service::sd_watchdog_interval();
  int64_t last_watchdog_ns_ = 0, last_status_ns_ = 0, started_ns_ = 0;
  const int64_t stall_ns_ = int64_t(std::max(0.1, config_.source.stall_timeout_s) * 1e9);
  double busy_s_ = 0;
  uint64_t frames_ = 0, events_ = 0, headless_ids_ = 0;
  bool finished_ = false;
  RateMeter rate_{5.0};
  StageHistograms histograms_;
  LatencyHistogram frame_latency_;
  bool floor_known_ = false;
  double floor_height_ = 0, floor_tilt_ = 0;
  std::string logged_state_;
  // The newest frame's picture (the web view's depth view, at most 5 a second) and the pictures
  // kept with action_started and alert events. Buffers reused: no allocation per frame.
  service::FramePicture picture_;
  std::vector<uint32_t> picture_pixels_;
  int64_t last_picture_ns_ = 0;
};

io::SourceOptions source_options(const Config& config, const RunOptions& options) {
  io::SourceOptions o = config.source;
  if (options.fast) o.paced = false;
  return o;
}

Daemon::Daemon(Config config, const RunOptions& options)
    : options_(options),
      config_(std::move(config)),
      source_options_(source_options(config_, options)),
      pipeline_(config_, source_->intrinsics(), located_.model, time_base_,
                PipelineOptions{options.use_masks, {}}),
      room_(config_, options.use_masks, pipeline_.background()),
      capture_(*source_, /*wait_when_full=*/!(source_->is_live() ||
                                              (source_options_.paced && source_options_.drop_when_behind))) {
  open_service();
}

void Daemon::open_service() {
  check_webhook_actions(config_.service, action_names(config_, model()));
  if (!options_.headless && config_.service.enabled) {
    server_ = std::make_unique<service::Server>(config_.service, make_option_table(config_).values());
    server_->set_model({located_.path, classes()});
    server_->start();
    logger_->info("serving on {} (port {})", config_.service.listen, server_->port());
    track_offset_ = server_->previous_run().max_track;
    close_previous_run();
  }
  if (config_.mqtt.enabled && !options_.headless) {
    if (!server_)
      throw InputError("mqtt.enabled needs service.enabled = true (the event store is the MQTT queue)");
    mqtt_ = std::make_unique<service::MqttPublisher>(config_.mqtt, camera_name_,
                                                     service::resolve_store_path(config_.service), classes());
    mqtt_->start();
  }
}

// A killed run's open actions, then its open tracks, end where it was last heard of. (Two passes,
// not std::stable_partition: its temporary buffer comes from the nothrow operator new, which the
// allocation-counting tests do not replace.)
void Daemon::close_previous_run() {
  const auto& prev = server_->previous_run();
  for (const bool actions : {true, false})
    for (service::Event e : prev.open) {
      if ((e.type == service::EventType::action_started) != actions) continue;
      e.id = 0;
      e.type = e.type == service::EventType::track_new ? service::EventType::track_lost
                                                       : service::EventType::action_ended;
      e.end_time = std::max(e.start_time, prev.last_event_time);
      e.reason = "restart";
      e.id = server_->publish(e);
      print_line(service::to_json(e));
    }
  if (!prev.open.empty())
    logger_->warn("the last run ended without closing {} tracks and actions: closed now (reason \"restart\")",
                  prev.open.size());
}

void Daemon::start() {
  capture_.start(g_stop);
  service::sd_notify("READY=1\nSTATUS=processing " + source_->describe());
  last_watchdog_ns_ = monotonic_ns();
  started_ns_ = monotonic_ns();
}

void Daemon::run() {
  while (!g_stop) {
    serve_signals();
    // Waits up to 100 ms, also once the input has ended (FrameQueue::pop never returns at once
    // on a closed queue), so the loop never spins.
    std::optional<Frame> frame = capture_.queue().pop(std::chrono::milliseconds(100));
    if (frame) {
      process(*frame);
    } else if (capture_.queue().closed_and_empty() && !finished_ && input_ended()) {
      break;
    }
    // The status is refreshed on a timer, also without frames.
    const int64_t now = monotonic_ns();
    if (server_ && now - last_status_ns_ > 250'000'000) {
      last_status_ns_ = now;
      publish_status(now);
    }
  }
}

// A SIGHUP's reload, and the watchdog's heartbeat (run() passes here at least every 100 ms).
void Daemon::serve_signals() {
  if (g_reload.exchange(false)) reload(options_, config_, server_.get());
  if (watchdog_ && monotonic_ns() - last_watchdog_ns_ > watchdog_->count() * 500) {
    service::sd_notify("WATCHDOG=1");
    last_watchdog_ns_ = monotonic_ns();
  }
}

void Daemon::process(Frame& frame) {
  const int64_t t0 = monotonic_ns();
  pipeline_.process(frame);
  const int64_t t1 = monotonic_ns();
  busy_s_ += (t1 - t0) * 1e-9;
  frame_latency_.add((t1 - capture_.arrival_ns(frame.index)) * 1e-9);
  ++frames_;
  rate_.add(t1);
  histograms_.add(pipeline_.times());
  note_floor();
  if (options_.print_frames) print_line(frame_line(frame.index, pipeline_.stream_time(), pipeline_.people()));
  const auto& events = pipeline_.events();
  const bool snapshots = std::any_of(events.begin(), events.end(),
                                     [](const service::Event& e) { return service::keeps_snapshot(e.type); });
  const bool picture_due = monotonic_ns() - last_picture_ns_ >= 200'000'000;
  if (server_ && (snapshots || picture_due))
    fill_frame_picture(frame, pipeline_, time_base_ + pipeline_.stream_time(), picture_, picture_pixels_);
  if (server_ && picture_due) {
    server_->update_frame(picture_);
    last_picture_ns_ = monotonic_ns();
  }
  emit(events, server_ && snapshots ? &picture_ : nullptr);
  capture_.queue().recycle(std::move(frame));
  room_.save_when_due(config_.perception.background.save_interval_s);
}

void Daemon::note_floor() {
  double h, tilt;
  if (!pipeline_.floor_seen(h, tilt)) return;
  if (!floor_known_)
    logger_->info("floor found: the camera is {:.2f} m above it, pitched down {:.1f} degrees", h, tilt);
  floor_known_ = true, floor_height_ = h, floor_tilt_ = tilt;
}

// The recording ended (or the input failed): closes open actions and tracks. True when the run
// ends with it (headless, --exit-at-end); else the daemon keeps serving the stored events.
bool Daemon::input_ended() {
  pipeline_.finish();
  emit(pipeline_.events(), nullptr);
  finished_ = true;
  const std::string state = capture_.failed() ? "failed" : "ended";
  logger_->info("input {} after {} frames", state, frames_);
  if (options_.headless || options_.exit_at_end) return true;
  service::sd_notify("STATUS=input " + state + "; serving stored events");
  return false;
}

// `frame_picture`: the picture of the frame the events happened at (null: none, e.g. at the end).
void Daemon::emit(const std::vector<service::Event>& events, const service::FramePicture* frame_picture) {
  for (const auto& e : events) {
    service::Event copy = e;
    copy.track += track_offset_;
    if (server_ && frame_picture && service::keeps_snapshot(e.type))
      copy.snapshot_png = event_snapshot_png(*frame_picture, e.track);
    copy.id = server_ ? server_->publish(copy) : ++headless_ids_;  // headless: ids of this run
    if (mqtt_) mqtt_->notify(copy.id);
    ++events_;
    nlohmann::json line = service::to_json(copy);
    line["name"] = camera_name_;
    print_line(line);
  }
}

void Daemon::publish_status(int64_t now) {
  std::vector<service::TrackSnapshot> tracks;
  for (auto& p : pipeline_.people()) tracks.push_back(snapshot(p, track_offset_));
  if (mqtt_) mqtt_->update_tracks(tracks, wall_seconds());
  server_->update_tracks(std::move(tracks));
  server_->update_status(status(now));
}

service::StatusSnapshot Daemon::status(int64_t now) {
  service::StatusSnapshot st;
  st.camera_state = camera_state(now);
  if (st.camera_state != logged_state_) {
    if (st.camera_state == "stalled")
      logger_->warn("input: no frame for {:.1f} s (stalled)", config_.source.stall_timeout_s);
    logged_state_ = st.camera_state;
  }
  st.camera_ok = st.camera_state == "connected" || st.camera_state == "playing" || st.camera_state == "ended";
  st.source = config_.general.input;
  st.model = located_.path.empty() ? "none" : located_.path;
  // Frames over the last 5 s of wall time; 0 as soon as the input stalls or ends.
  st.fps = st.camera_state == "connected" || st.camera_state == "playing" ? rate_.rate(now) : 0.0;
  st.frames = frames_;
  st.dropped_frames = capture_.queue().dropped();
  st.people = int(pipeline_.people().size());
  const int64_t last = capture_.last_frame_ns();
  st.last_frame_age_s = last ? (now - last) * 1e-9 : -1.0;
  const auto& tm = pipeline_.times();
  st.stage_latency_s = {{"perception", tm.perception},
                        {"tracking", tm.tracking},
                        {"flow", tm.flow},
                        {"recognition", tm.recognition},
                        {"total", tm.total}};
  st.stage_histograms = histograms_.h;
  st.floor_found = floor_known_;
  st.camera_height_m = floor_height_;
  st.camera_tilt_deg = floor_tilt_;
  if (mqtt_) st.mqtt = mqtt_->counters();
  return st;
}

// What the input is doing now.
std::string Daemon::camera_state(int64_t now) const {
  if (finished_) return capture_.failed() ? "failed" : "ended";
  const int64_t last = capture_.last_frame_ns();
  if (!source_->is_live()) return last ? "playing" : "starting";
  if (capture_.reconnecting()) return "reconnecting";
  if (last == 0) return now - started_ns_ > stall_ns_ ? "stalled" : "starting";
  return now - last > stall_ns_ ? "stalled" : "connected";
}

int Daemon::stop() {
  service::sd_notify("STOPPING=1");
  g_stop = true;
  capture_.stop();
  if (!finished_) {
    pipeline_.finish();
    emit(pipeline_.events(), nullptr);
  }
  room_.save();
  if (server_) server_->stop(std::chrono::seconds(5));  // commits what is left, then MQTT sends it
  if (mqtt_) mqtt_->stop(std::chrono::seconds(2));
  print_line(summary());
  return capture_.failed() ? 1 : 0;
}

nlohmann::json Daemon::summary() const {
  return {{"type", "summary"},
          {"frames", frames_},
          {"people_seen", pipeline_.people_seen()},
          {"events", events_},
          {"dropped_frames", capture_.queue().dropped()},
          {"fps", busy_s_ > 0 ? frames_ / busy_s_ : 0.0},
          {"frame_latency_p50_s", frame_latency_.quantile(0.50)},
          {"frame_latency_p99_s", frame_latency_.quantile(0.99)},
          {"wall_seconds", (monotonic_ns() - started_ns_) * 1e-9},
          {"input_failed", capture_.failed()}};
}

}  // namespace

int run_daemon(Config config, const RunOptions& options) {
  install_signal_handlers();
  g_stop = false;
  config.service.name =
      service::resolve_camera_name(config.general.name);  // in every API answer, event and metric
  Daemon daemon(std::move(config), options);
  daemon.start();
  daemon.run();
  return daemon.stop();
}

}  // namespace actiond::app
