#include "actiond/service/mqtt_publisher.hpp"

#include "actiond/core/clock.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/service/event_store.hpp"
#include "actiond/service/ha_discovery.hpp"

#include <mosquitto.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <deque>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>
#include <unordered_map>

namespace actiond::service {

std::string read_mqtt_password_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw InputError("mqtt.password_file '" + path + "': cannot read it: " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw InputError("mqtt.password_file '" + path + "': not a regular file");
  if (st.st_mode & (S_IROTH | S_IWOTH))
    throw InputError("mqtt.password_file '" + path +
                     "': refusing a password file that every user may read or write; run: chmod o-rw '" +
                     path + "'");
  std::ifstream f(path);
  if (!f) throw InputError("mqtt.password_file '" + path + "': cannot read it");
  std::stringstream s;
  s << f.rdbuf();
  std::string pw = s.str();
  while (!pw.empty() && (pw.back() == '\n' || pw.back() == '\r')) pw.pop_back();
  if (pw.empty())
    throw InputError("mqtt.password_file '" + path + "': the file is empty (expected the password)");
  return pw;
}

namespace {

std::once_flag mosquitto_init_once;

double mqtt_mono_s() { return monotonic_ns() * 1e-9; }

void check_readable(const std::string& key, const std::string& path) {
  if (path.empty()) return;
  std::ifstream f(path);
  if (!f) throw InputError("mqtt." + key + " '" + path + "': cannot read it: " + std::strerror(errno));
}

}  // namespace

struct MqttPublisher::Impl {
  MqttParams p;
  std::string name;
  std::string store_path;
  MqttTopics topics;
  std::string client_id;
  std::string password;

  // Shared with other threads (under mu).
  mutable std::mutex mu;
  bool stop_requested = false;
  std::chrono::milliseconds stop_deadline{2000};
  uint64_t notified = 0;  // the largest event id announced by notify()
  std::vector<TrackSnapshot> tracks;
  double tracks_time = 0;
  bool tracks_fresh = false;

  std::atomic<bool> running{false};
  std::atomic<bool> connected{false};
  std::atomic<uint64_t> connects{0}, connect_failures{0}, events_sent{0}, events_acked{0}, events_skipped{0},
      state_messages{0}, cursor_now{0};
  std::atomic<double> down_since{0};  // mqtt_mono_s() when the session was lost (or start())

  // The thread's own (callbacks run on it too).
  mosquitto* mosq = nullptr;
  int wake_fd = -1;
  std::thread thread;
  std::unique_ptr<EventStore> store;
  bool ever_tried = false;
  bool session = false;         // CONNACK accepted and not lost since
  bool just_connected = false;  // set by on_connect: publish the state messages
  double next_attempt = 0, backoff = 0;
  bool failing = false;  // the last attempt failed (log the first failure of a run only)
  struct InFlight {
    uint64_t event_id;
    bool acked;
  };
  std::deque<InFlight> inflight;                // events handed to libmosquitto, in send order
  std::unordered_map<int, uint64_t> mid_event;  // message id -> event id (events only)
  uint64_t sent_max = 0;                        // the largest event id handed over
  uint64_t cursor = 0;                          // every event up to here is acknowledged
  uint64_t persisted = 0;
  double last_persist = 0, last_store_poll = 0, last_tracks = -1e9;
  std::vector<std::string> actions;        // known action names (counts and discovery)
  std::map<std::string, int> counts_sent;  // retained counts as last published
  std::string tracks_sent;                 // retained tracks payload as last published
  std::vector<TrackSnapshot> latest;       // the newest tracks taken from the slot
  double latest_time = 0;
  bool have_tracks = false;
  std::string last_error;  // libmosquitto's last error message (for the connection log)
  int offline_mid = -1;    // the "offline" sent by stop()
  bool offline_acked = false;

  void run();
  void attempt_connect(double now);
  void connection_lost(double now);
  void pump_events(double now);
  void publish_state(double now, bool force);
  void publish_discovery();
  bool publish(const std::string& topic, const std::string& payload, bool retain, int* mid = nullptr);
  void acked(int mid);
  void persist_cursor(double now, bool force);
  void flush_and_disconnect(double deadline);
};

MqttPublisher::MqttPublisher(MqttParams params, std::string name, std::string store_path,
                             std::vector<std::string> actions)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.p = std::move(params);
  s.name = std::move(name);
  s.store_path = std::move(store_path);
  std::string prefix = s.p.topic_prefix;
  while (!prefix.empty() && prefix.back() == '/') prefix.pop_back();
  s.topics = {prefix, s.name};
  s.client_id = s.p.client_id.empty() ? "actiond-" + s.name : s.p.client_id;
  s.actions = std::move(actions);
  // Alert actions have a count topic from the start: the HA binary sensors read it.
  for (const auto& a : s.p.alert_actions)
    if (std::find(s.actions.begin(), s.actions.end(), a) == s.actions.end()) s.actions.push_back(a);
}

MqttPublisher::~MqttPublisher() {
  stop(std::chrono::milliseconds(500));
  if (impl_->mosq) mosquitto_destroy(impl_->mosq);
  if (impl_->wake_fd >= 0) ::close(impl_->wake_fd);
}

const MqttTopics& MqttPublisher::topics() const { return impl_->topics; }

void MqttPublisher::start() {
  Impl& s = *impl_;
  if (s.running) return;
  auto fail = [](const std::string& what) { throw InputError(what); };
  if (s.p.topic_prefix.empty() || s.p.topic_prefix.find_first_of("+#") != std::string::npos)
    fail("mqtt.topic_prefix '" + s.p.topic_prefix + "': must be non-empty, without '+' or '#'");
  if (s.p.qos < 0 || s.p.qos > 1) fail("mqtt.qos: expected 0 or 1");
  if (s.p.tls_cert_file.empty() != s.p.tls_key_file.empty())
    fail("mqtt.tls: cert_file and key_file go together (a client certificate and its key)");
  if (s.p.tls_ca_file.empty() && !s.p.tls_cert_file.empty())
    fail("mqtt.tls: cert_file without ca_file (set ca_file to turn TLS on)");
  check_readable("tls.ca_file", s.p.tls_ca_file);
  check_readable("tls.cert_file", s.p.tls_cert_file);
  check_readable("tls.key_file", s.p.tls_key_file);
  if (!s.p.password_file.empty()) {
    if (s.p.username.empty()) fail("mqtt.password_file is set but mqtt.username is empty");
    s.password = read_mqtt_password_file(s.p.password_file);
  }

  s.down_since = mqtt_mono_s();
  std::call_once(mosquitto_init_once, [] { mosquitto_lib_init(); });
  s.mosq = mosquitto_new(s.client_id.c_str(), /*clean_session=*/true, &s);
  if (!s.mosq) fail("mqtt: cannot create the client (client_id '" + s.client_id + "')");
  mosquitto_int_option(s.mosq, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V311);
  mosquitto_max_inflight_messages_set(s.mosq, unsigned(std::max(1, s.p.max_inflight)));
  const std::string offline = "offline";
  if (mosquitto_will_set(s.mosq, s.topics.availability().c_str(), int(offline.size()), offline.data(),
                         s.p.qos,
                         /*retain=*/true) != MOSQ_ERR_SUCCESS)
    fail("mqtt: the will on '" + s.topics.availability() + "' was refused (topic_prefix or name)");
  if (!s.p.username.empty() &&
      mosquitto_username_pw_set(s.mosq, s.p.username.c_str(),
                                s.password.empty() ? nullptr : s.password.c_str()) != MOSQ_ERR_SUCCESS)
    fail("mqtt.username: refused by libmosquitto");
  if (!s.p.tls_ca_file.empty()) {
    int rc = mosquitto_tls_set(s.mosq, s.p.tls_ca_file.c_str(), nullptr,
                               s.p.tls_cert_file.empty() ? nullptr : s.p.tls_cert_file.c_str(),
                               s.p.tls_key_file.empty() ? nullptr : s.p.tls_key_file.c_str(), nullptr);
    if (rc != MOSQ_ERR_SUCCESS) fail(std::string("mqtt.tls: ") + mosquitto_strerror(rc));
    rc = mosquitto_tls_opts_set(s.mosq, /*SSL_VERIFY_PEER*/ 1, "tlsv1.2", nullptr);
    if (rc != MOSQ_ERR_SUCCESS) fail(std::string("mqtt.tls: ") + mosquitto_strerror(rc));
  }
  mosquitto_connect_callback_set(s.mosq, [](mosquitto* m, void* obj, int rc) {
    auto* self = static_cast<Impl*>(obj);
    if (rc == 0) {
      self->session = true;
      self->just_connected = true;
      return;
    }
    // Refused (bad credentials, not authorised, ...): retried with backoff, logged once a run.
    if (!self->failing)
      log::get("mqtt")->error("mqtt: {}:{} refused the connection: {}", self->p.host, self->p.port,
                              mosquitto_connack_string(rc));
    self->failing = true;  // counted when the socket closes (connection_lost)
    mosquitto_disconnect(m);
  });
  // libmosquitto's own errors (a TLS verification failure, ...) say why a connection failed.
  mosquitto_log_callback_set(s.mosq, [](mosquitto*, void* obj, int level, const char* text) {
    if (level & MOSQ_LOG_ERR) static_cast<Impl*>(obj)->last_error = text;
  });
  mosquitto_disconnect_callback_set(
      s.mosq, [](mosquitto*, void* obj, int) { static_cast<Impl*>(obj)->session = false; });
  mosquitto_publish_callback_set(s.mosq,
                                 [](mosquitto*, void* obj, int mid) { static_cast<Impl*>(obj)->acked(mid); });

  s.store = std::make_unique<EventStore>(s.store_path);
  if (auto c = s.store->mqtt_cursor(s.topics.events())) {
    s.cursor = *c;
  } else {
    // The first start on this topic: what was stored before MQTT was turned on is not replayed.
    s.cursor = s.store->next_id() - 1;
    s.store->set_mqtt_cursor(s.topics.events(), s.cursor);
  }
  s.sent_max = s.persisted = s.cursor;
  s.cursor_now = s.cursor;
  s.backoff = s.p.reconnect_min_s;
  s.wake_fd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (s.wake_fd < 0) fail(std::string("mqtt: eventfd: ") + std::strerror(errno));
  const uint64_t waiting = s.store->next_id() - 1 - s.cursor;
  log::get("mqtt")->info("mqtt: publishing to {}:{}{} as '{}' under {}/ ({} stored events waiting)", s.p.host,
                         s.p.port, s.p.tls_ca_file.empty() ? "" : " (TLS)", s.client_id, s.topics.base(),
                         waiting);
  s.running = true;
  s.thread = std::thread([&s] { s.run(); });
}

void MqttPublisher::notify(uint64_t event_id) {
  Impl& s = *impl_;
  if (!s.running || event_id == 0) return;
  {
    std::lock_guard lock(s.mu);
    s.notified = std::max(s.notified, event_id);
  }
  const uint64_t one = 1;
  (void)!::write(s.wake_fd, &one, sizeof one);
}

void MqttPublisher::update_tracks(std::vector<TrackSnapshot> tracks, double time) {
  Impl& s = *impl_;
  if (!s.running) return;
  {
    std::lock_guard lock(s.mu);
    s.tracks.swap(tracks);
    s.tracks_time = time;
    s.tracks_fresh = true;
  }
  const uint64_t one = 1;
  (void)!::write(s.wake_fd, &one, sizeof one);
}

void MqttPublisher::stop(std::chrono::milliseconds deadline) {
  Impl& s = *impl_;
  if (!s.running) return;
  {
    std::lock_guard lock(s.mu);
    s.stop_requested = true;
    s.stop_deadline = deadline;
  }
  const uint64_t one = 1;
  (void)!::write(s.wake_fd, &one, sizeof one);
  s.thread.join();
  s.running = false;
  s.connected = false;
  log::get("mqtt")->info("mqtt: stopped ({} events acknowledged, cursor at {})", s.events_acked.load(),
                         s.cursor);
}

MqttCounters MqttPublisher::counters() const {
  const Impl& s = *impl_;
  MqttCounters c;
  c.connected = s.connected;
  c.connects = s.connects;
  c.connect_failures = s.connect_failures;
  c.events_sent = s.events_sent;
  c.events_acked = s.events_acked;
  c.events_skipped = s.events_skipped;
  c.state_messages = s.state_messages;
  c.cursor = s.cursor_now;
  {
    std::lock_guard lock(s.mu);
    c.queued = s.notified > c.cursor ? s.notified - c.cursor : 0;
  }
  c.disconnected_s = c.connected || !s.running ? 0.0 : mqtt_mono_s() - s.down_since;
  return c;
}

bool MqttPublisher::Impl::publish(const std::string& topic, const std::string& payload, bool retain,
                                  int* mid) {
  const int rc =
      mosquitto_publish(mosq, mid, topic.c_str(), int(payload.size()), payload.data(), p.qos, retain);
  if (rc != MOSQ_ERR_SUCCESS) {
    log::get("mqtt")->debug("mqtt: publish to {} failed: {}", topic, mosquitto_strerror(rc));
    return false;
  }
  return true;
}

void MqttPublisher::Impl::acked(int mid) {
  if (mid == offline_mid) offline_acked = true;
  auto it = mid_event.find(mid);
  if (it == mid_event.end()) return;  // a state message
  const uint64_t id = it->second;
  mid_event.erase(it);
  ++events_acked;
  for (auto& f : inflight)
    if (f.event_id == id) f.acked = true;
  // The cursor moves over the acknowledged prefix only: an event acknowledged out of turn (never
  // on one connection) waits for those before it.
  while (!inflight.empty() && inflight.front().acked) {
    cursor = inflight.front().event_id;
    inflight.pop_front();
  }
  cursor_now = cursor;
}

void MqttPublisher::Impl::attempt_connect(double now) {
  int rc = ever_tried ? mosquitto_reconnect_async(mosq)
                      : mosquitto_connect_async(mosq, p.host.c_str(), p.port, p.keepalive_s);
  ever_tried = true;
  if (rc == MOSQ_ERR_SUCCESS) return;  // the CONNACK (or the failure) comes through the socket
  if (!failing)
    log::get("mqtt")->warn("mqtt: cannot connect to {}:{}: {}; retrying every {}-{} s", p.host, p.port,
                           rc == MOSQ_ERR_ERRNO ? std::strerror(errno) : mosquitto_strerror(rc),
                           p.reconnect_min_s, p.reconnect_max_s);
  failing = true;
  ++connect_failures;
  next_attempt = now + backoff;
  backoff = std::min(backoff * 2, p.reconnect_max_s);
}

void MqttPublisher::Impl::connection_lost(double now) {
  if (connected) down_since = now;
  if (connected) {
    log::get("mqtt")->warn("mqtt: connection to {}:{} lost; events queue in the store ({} in flight)", p.host,
                           p.port, inflight.size());
  } else {
    if (!failing)
      log::get("mqtt")->warn("mqtt: cannot connect to {}:{}{}; retrying", p.host, p.port,
                             last_error.empty() ? "" : ": " + last_error);
    failing = true;
    ++connect_failures;
  }
  session = false;
  connected = false;
  next_attempt = now + backoff;
  backoff = std::min(backoff * 2, p.reconnect_max_s);
}

void MqttPublisher::Impl::pump_events(double now) {
  // More than queue_max waiting (a broker away for very long): skip the oldest, counted. Only
  // with nothing in flight, so that the cursor never passes an event that is still being sent.
  if (inflight.empty() && now - last_store_poll >= 1.0) {
    const uint64_t newest = store->next_id() - 1;
    if (newest > cursor + uint64_t(p.queue_max)) {
      const uint64_t skip = newest - uint64_t(p.queue_max) - cursor;
      log::get("mqtt")->error(
          "mqtt: {} events waited longer than mqtt.queue_max allows; skipping the oldest {}", newest - cursor,
          skip);
      events_skipped += skip;
      cursor = sent_max = newest - uint64_t(p.queue_max);
      cursor_now = cursor;
    }
  }
  last_store_poll = now;
  while (inflight.size() < size_t(p.max_inflight)) {
    EventQuery q;
    q.cursor = sent_max;
    q.newest_first = false;
    q.limit = size_t(p.max_inflight) - inflight.size();
    std::vector<Event> batch;
    try {
      batch = store->query(q);
    } catch (const std::exception& e) {
      log::get("mqtt")->error("mqtt: reading the queue from the store failed: {}", e.what());
      return;
    }
    if (batch.empty()) return;
    for (const Event& e : batch) {
      int mid = 0;
      if (!publish(topics.events(), event_payload(e, name), false, &mid)) return;
      inflight.push_back({e.id, false});
      mid_event[mid] = e.id;
      sent_max = e.id;
      ++events_sent;
    }
  }
}

void MqttPublisher::Impl::publish_discovery() {
  for (const auto& m : ha_discovery_messages(topics, p, actions))
    if (publish(m.topic, m.payload, m.retain)) ++state_messages;
}

void MqttPublisher::Impl::publish_state(double now, bool force) {
  {
    std::lock_guard lock(mu);
    if (tracks_fresh) {
      latest.swap(tracks);
      latest_time = tracks_time;
      tracks_fresh = false;
      have_tracks = true;
    }
  }
  if (!force && (!have_tracks || now - last_tracks < 1.0 / std::max(0.01, p.tracks_max_hz))) return;
  last_tracks = now;
  have_tracks = false;
  const std::string payload = tracks_payload(latest, latest_time, name);
  if (force || payload != tracks_sent) {
    if (publish(topics.tracks(), payload, true)) ++state_messages;
    tracks_sent = payload;
  }
  bool new_action = false;
  for (const auto& t : latest)
    if (!t.action.empty() && std::find(actions.begin(), actions.end(), t.action) == actions.end()) {
      actions.push_back(t.action);
      new_action = true;
    }
  if (new_action && p.home_assistant && !force) publish_discovery();
  for (const auto& [action, n] : action_counts(latest, actions)) {
    auto it = counts_sent.find(action);
    if (!force && it != counts_sent.end() && it->second == n) continue;
    if (publish(topics.action(action), std::to_string(n), true)) ++state_messages;
    counts_sent[action] = n;
  }
}

void MqttPublisher::Impl::persist_cursor(double now, bool force) {
  // At most every 100 ms: after a crash, at most that much acknowledged traffic is sent again
  // (duplicates, which QoS 1 allows), and the store's writer lock is rarely taken from here.
  if (cursor == persisted || (!force && now - last_persist < 0.1)) return;
  try {
    store->set_mqtt_cursor(topics.events(), cursor);
    persisted = cursor;
    last_persist = now;
  } catch (const std::exception& e) {
    log::get("mqtt")->warn("mqtt: saving the cursor failed (retrying): {}", e.what());
  }
}

void MqttPublisher::Impl::flush_and_disconnect(double deadline) {
  // Send what the service committed last and wait for the acknowledgements, then "offline" (after
  // the events, so that a subscriber sees it last), while time is left. What is not acknowledged
  // stays after the cursor, for the next start.
  auto serve = [&] {
    pollfd fd{mosquitto_socket(mosq), short(POLLIN | (mosquitto_want_write(mosq) ? POLLOUT : 0)), 0};
    if (::poll(&fd, 1, 20) > 0) {
      if (fd.revents & (POLLIN | POLLERR | POLLHUP)) mosquitto_loop_read(mosq, 64);
      if (mosquitto_socket(mosq) >= 0 && (fd.revents & POLLOUT)) mosquitto_loop_write(mosq, 64);
    }
  };
  auto live = [&] { return session && mosquitto_socket(mosq) >= 0 && mqtt_mono_s() < deadline; };
  while (live()) {
    last_store_poll = mqtt_mono_s();  // no queue_max skipping while stopping
    pump_events(mqtt_mono_s());
    if (inflight.empty() && !mosquitto_want_write(mosq)) break;
    serve();
  }
  if (live()) {
    const std::string offline = "offline";
    if (mosquitto_publish(mosq, &offline_mid, topics.availability().c_str(), int(offline.size()),
                          offline.data(), p.qos, true) == MOSQ_ERR_SUCCESS)
      ++state_messages;
    while (live() && (mosquitto_want_write(mosq) || (p.qos > 0 && !offline_acked))) serve();
  }
  if (mosquitto_socket(mosq) >= 0) {
    mosquitto_disconnect(mosq);  // a clean DISCONNECT: the broker drops the will ("offline" was sent)
    mosquitto_loop_write(mosq, 4);
  }
  session = false;
  connected = false;
}

void MqttPublisher::Impl::run() {
  auto logger = log::get("mqtt");
  int was_fd = -1;
  while (true) {
    double deadline = 0;
    uint64_t want = 0;
    {
      std::lock_guard lock(mu);
      want = notified;
      if (stop_requested) deadline = mqtt_mono_s() + std::chrono::duration<double>(stop_deadline).count();
    }
    if (deadline > 0) {
      flush_and_disconnect(deadline);
      persist_cursor(mqtt_mono_s(), true);
      return;
    }
    double now = mqtt_mono_s();
    if (mosquitto_socket(mosq) < 0) {
      if (was_fd >= 0) connection_lost(now);  // closed by libmosquitto: lost, refused or timed out
      was_fd = -1;
      if (now >= next_attempt) attempt_connect(now);
    }
    if (just_connected) {
      just_connected = false;
      connected = true;
      ++connects;
      backoff = p.reconnect_min_s;
      logger->info("mqtt: connected to {}:{} ({} events waiting)", p.host, p.port,
                   store->next_id() - 1 - cursor);
      failing = false;
      if (publish(topics.availability(), "online", true)) ++state_messages;
      if (p.home_assistant) publish_discovery();
      publish_state(now, /*force=*/true);
    }
    if (session) {
      pump_events(now);
      publish_state(now, false);
    }
    persist_cursor(now, false);

    const int fd = mosquitto_socket(mosq);
    was_fd = fd;
    int timeout_ms = 1000;
    if (fd < 0)
      timeout_ms = int(std::clamp((next_attempt - now) * 1000.0, 1.0, 1000.0));
    else if (session && want > sent_max && inflight.size() < size_t(p.max_inflight))
      timeout_ms = 5;  // announced, not yet committed by the service: look again soon
    else if (session)
      timeout_ms = 100;  // tracks at up to tracks_max_hz; keepalive
    pollfd fds[2] = {{wake_fd, POLLIN, 0},
                     {fd, short(POLLIN | (mosquitto_want_write(mosq) ? POLLOUT : 0)), 0}};
    const int n = ::poll(fds, fd >= 0 ? 2 : 1, timeout_ms);
    if (n > 0 && (fds[0].revents & POLLIN)) {
      uint64_t v;
      while (::read(wake_fd, &v, sizeof v) > 0) {
      }
    }
    if (fd >= 0) {
      int rc = MOSQ_ERR_SUCCESS;
      if (n > 0 && (fds[1].revents & (POLLIN | POLLERR | POLLHUP))) rc = mosquitto_loop_read(mosq, 64);
      if (rc == MOSQ_ERR_SUCCESS && mosquitto_socket(mosq) >= 0 && n > 0 && (fds[1].revents & POLLOUT))
        rc = mosquitto_loop_write(mosq, 64);
      if (mosquitto_socket(mosq) >= 0) mosquitto_loop_misc(mosq);  // keepalive pings
      if (rc != MOSQ_ERR_SUCCESS) logger->debug("mqtt: loop: {}", mosquitto_strerror(rc));
    }
  }
}

}  // namespace actiond::service
