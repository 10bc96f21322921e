#include "actiond/service/server.hpp"

#include "actiond/core/clock.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/service/crypto.hpp"
#include "actiond/service/event_json.hpp"
#include "actiond/service/event_store.hpp"
#include "actiond/service/http_api.hpp"
#include "actiond/service/webhook_dispatcher.hpp"
#include "actiond/service/websocket_session.hpp"

#include <event2/buffer.h>
#include <event2/bufferevent.h>
#include <event2/event.h>
#include <event2/http.h>
#include <event2/thread.h>

#include <arpa/inet.h>
#include <dirent.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <unordered_map>

namespace actiond::service {

std::string resolve_store_path(const ServiceParams& p) {
  if (!p.store_path.empty()) return p.store_path;
  // systemd's StateDirectory= sets $STATE_DIRECTORY (a colon-separated list: take the first).
  if (const char* sd = std::getenv("STATE_DIRECTORY"); sd && *sd) {
    std::string dir(sd);
    return dir.substr(0, dir.find(':')) + "/events.db";
  }
  return "actiond-events.db";
}

std::string read_token_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw InputError("service.token_file '" + path + "': cannot read it: " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw InputError("service.token_file '" + path + "': not a regular file");
  if (st.st_mode & (S_IROTH | S_IWOTH))
    throw InputError("service.token_file '" + path +
                     "': refusing a token file that every user may read or write "
                     "(mode " +
                     fmt::format("{:04o}", st.st_mode & 07777) + "); run: chmod o-rw '" + path + "'");
  std::ifstream f(path);
  if (!f) throw InputError("service.token_file '" + path + "': cannot read it");
  std::stringstream s;
  s << f.rdbuf();
  std::string t = s.str();
  const char* ws = " \t\r\n";
  t.erase(0, t.find_first_not_of(ws));
  t.erase(t.find_last_not_of(ws) + 1);
  if (t.empty())
    throw InputError("service.token_file '" + path + "': the file is empty (expected the token)");
  if (t.find_first_of(ws) != std::string::npos)
    throw InputError("service.token_file '" + path + "': the token must be one word without spaces");
  return t;
}

namespace {

// `key = "value"` inside a TOML fragment (e.g. the dump of [[service.webhooks]]): the value
// is replaced, for every key ending in one of `names`.
std::string redact_assignments(std::string v) {
  for (const char* name : {"secret", "token", "password"}) {
    const size_t n = std::strlen(name);
    for (size_t pos = v.find(name); pos != std::string::npos; pos = v.find(name, pos + n)) {
      size_t i = pos + n;
      while (i < v.size() && (v[i] == ' ' || v[i] == '\t')) ++i;
      if (i >= v.size() || v[i] != '=') continue;
      ++i;
      while (i < v.size() && (v[i] == ' ' || v[i] == '\t')) ++i;
      if (i >= v.size() || v[i] != '"') continue;
      size_t close = i + 1;
      while (close < v.size() && v[close] != '"') close += v[close] == '\\' ? 2 : 1;
      if (close >= v.size()) continue;
      v.replace(i, close - i + 1, "\"<redacted>\"");
    }
  }
  return v;
}

std::string redact_whsec(std::string v) {
  for (size_t pos = v.find("whsec_"); pos != std::string::npos; pos = v.find("whsec_", pos + 1)) {
    size_t end = pos + 6;
    while (end < v.size() && (std::isalnum(static_cast<unsigned char>(v[end])) || v[end] == '+' ||
                              v[end] == '/' || v[end] == '='))
      ++end;
    v.replace(pos, end - pos, "<redacted>");
  }
  return v;
}

// scheme://user:password@host -> scheme://<redacted>@host
std::string redact_userinfo(std::string v) {
  for (size_t pos = v.find("://"); pos != std::string::npos; pos = v.find("://", pos + 3)) {
    size_t i = pos + 3, end = i;
    while (end < v.size() && v[end] != '/' && v[end] != '@' && v[end] != '"' &&
           !std::isspace(static_cast<unsigned char>(v[end])))
      ++end;
    if (end < v.size() && v[end] == '@' && end > i) v.replace(i, end - i, "<redacted>");
  }
  return v;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> redact_config(
    std::vector<std::pair<std::string, std::string>> values) {
  for (auto& [k, v] : values) {
    std::string last = k.substr(k.rfind('.') == std::string::npos ? 0 : k.rfind('.') + 1);
    std::transform(last.begin(), last.end(), last.begin(), [](unsigned char c) { return std::tolower(c); });
    // token_file is a path, not a secret; every other *secret*/*token*/*password* key is.
    const bool secret_key = last != "token_file" && (last.find("secret") != std::string::npos ||
                                                     last.find("token") != std::string::npos ||
                                                     last.find("password") != std::string::npos);
    if (secret_key && !v.empty() && v != "\"\"") {
      v = "\"<redacted>\"";
      continue;
    }
    v = redact_userinfo(redact_whsec(redact_assignments(std::move(v))));
  }
  return values;
}

namespace {

std::once_flag threads_once;

double mono_s() { return monotonic_ns() * 1e-9; }

struct ListenAddress {
  std::string host;
  int port = 0;
};

ListenAddress parse_listen(const std::string& s) {
  ListenAddress a;
  size_t colon = s.rfind(':');
  if (colon == std::string::npos || colon + 1 >= s.size())
    throw InputError("service.listen '" + s + "': expected HOST:PORT (e.g. \"127.0.0.1:8080\")");
  a.host = s.substr(0, colon);
  if (a.host.size() >= 2 && a.host.front() == '[' && a.host.back() == ']')
    a.host = a.host.substr(1, a.host.size() - 2);
  if (a.host.empty())
    throw InputError("service.listen '" + s + "': no host (use 0.0.0.0 for every interface)");
  const std::string port = s.substr(colon + 1);
  if (port.find_first_not_of("0123456789") != std::string::npos || port.size() > 5 || std::stoi(port) > 65535)
    throw InputError("service.listen '" + s + "': the port must be a number 0..65535");
  a.port = std::stoi(port);
  return a;
}

// Peer of a socket, to recognise a watched connection's fd after it may have been reused.
std::string peer_of(int fd) {
  sockaddr_storage ss{};
  socklen_t len = sizeof ss;
  if (getpeername(fd, reinterpret_cast<sockaddr*>(&ss), &len) != 0) return {};
  return std::string(reinterpret_cast<const char*>(&ss), len);
}

// evhttp 2.1 answers a request it cannot take (a malformed request line or header, a head or body
// over its limits, an Expect it does not know) with an HTML page of its own, before any callback of
// ours runs; its error callback (evhttp_set_errorcb) came only in 2.2. So each connection's input
// buffer is guarded: the bytes the socket delivers are moved aside as they arrive (an evbuffer
// callback runs inside the read, before evhttp's read callback parses anything), and each request
// head goes back to evhttp only once it is complete and check_request_head() accepts it; the
// Content-Length bytes after it go back unchecked. A head that fails is replaced by a request of
// our own marked with X-Actiond-Guard (clients may not send that header): evhttp parses it after
// the requests before it, so answers stay in order, and Impl::handle() answers it with the JSON
// error and closes the connection. Everything after a refused head is dropped.
class InputGuard {
 public:
  InputGuard(bufferevent* bev, HeadLimits limits)
      : bev_(bev),
        in_(bufferevent_get_input(bev)),
        held_(evbuffer_new()),
        limits_(limits),
        created_(mono_s()) {
    entry_ = evbuffer_add_cb(in_, &InputGuard::on_change, this);
  }
  // The buffer may be gone with its connection: only held_ is ours to free.
  ~InputGuard() { evbuffer_free(held_); }
  InputGuard(const InputGuard&) = delete;
  InputGuard& operator=(const InputGuard&) = delete;

  // The connection became a WebSocket: hand back what is held and stop watching.
  void detach() {
    if (!entry_) return;
    evbuffer_remove_cb_entry(in_, entry_);
    entry_ = nullptr;
    add_to_input([&] { return evbuffer_add_buffer(in_, held_); });
  }
  // An upgrade request was answered without the takeover: its connection stays HTTP.
  void resume() {
    if (state_ != State::hold) return;
    state_ = State::heads;
    scan();
  }
  // The answer to the marked request (status 0 before a refusal).
  const HeadVerdict& refusal() const { return refusal_; }
  // Whether the connection is surely gone (its fd closed or reused), judged from the live fds.
  bool gone(const std::unordered_map<int, std::string>& live, double now, double timeout_s) const {
    if (fd_ < 0) return now - created_ > timeout_s + 5;  // never sent a byte: the sweep closed it
    auto it = live.find(fd_);
    return it == live.end() || it->second != peer_;
  }

 private:
  enum class State { heads, hold, refused };

  static void on_change(evbuffer* in, const evbuffer_cb_info* info, void* arg) {
    auto* g = static_cast<InputGuard*>(arg);
    const size_t added = std::min(info->n_added, evbuffer_get_length(in));
    if (g->busy_ || added == 0) return;
    if (g->fd_ < 0) g->fd_ = int(bufferevent_getfd(g->bev_)), g->peer_ = peer_of(g->fd_);
    // The bytes just read are the last n_added of the buffer: move them aside.
    g->busy_ = true;
    evbuffer* front = evbuffer_new();
    evbuffer_remove_buffer(in, front, evbuffer_get_length(in) - added);
    evbuffer_add_buffer(g->held_, in);
    evbuffer_add_buffer(in, front);
    evbuffer_free(front);
    g->busy_ = false;
    g->scan();
  }

  // A socket bufferevent keeps the end of its input frozen except while it reads (only the socket
  // may add there); the guard is part of that input path, also when it releases held bytes from
  // our handler (resume). Returns what `add` returned.
  template <class Add>
  int add_to_input(Add add) {
    busy_ = true;
    evbuffer_unfreeze(in_, 0);
    const int r = add();
    evbuffer_freeze(in_, 0);
    busy_ = false;
    return r;
  }

  // Gives evhttp the next `n` held bytes.
  bool release(size_t n) {
    return add_to_input([&] { return evbuffer_remove_buffer(held_, in_, n); }) == int(n);
  }

  void scan() {
    while (size_t len = evbuffer_get_length(held_)) {
      if (state_ == State::refused) {
        evbuffer_drain(held_, len);
        return;
      }
      if (state_ == State::hold) {
        // The handler decides soon; a client that floods meanwhile is refused.
        if (len > limits_.max_head + limits_.max_body)
          refuse({413, "body_too_large", "too much data sent before the upgrade was answered"});
        return;
      }
      if (body_left_ > 0) {
        const size_t n = size_t(std::min<uint64_t>(body_left_, len));
        if (!release(n)) return;
        body_left_ -= n;
        continue;
      }
      const size_t avail = std::min(len, limits_.max_head + 1);
      const std::string_view part(reinterpret_cast<const char*>(evbuffer_pullup(held_, ssize_t(avail))),
                                  avail);
      const size_t end = head_end(part);
      if (end == std::string_view::npos) {
        HeadVerdict v = check_partial_head(part, limits_);
        if (v.status) refuse(std::move(v));
        return;
      }
      HeadVerdict v = check_request_head(part.substr(0, end), limits_);
      if (v.status) return refuse(std::move(v));
      if (!release(end)) return;
      body_left_ = v.body_bytes;
      if (v.upgrade) state_ = State::hold;
    }
  }

  // Bytes up to and with the blank line that ends the head at the front of `s`, or npos.
  static size_t head_end(std::string_view s) {
    for (size_t pos = 0, nl; (nl = s.find('\n', pos)) != std::string_view::npos; pos = nl + 1)
      if (nl == pos || (nl == pos + 1 && s[pos] == '\r')) return nl + 1;
    return std::string_view::npos;
  }

  void refuse(HeadVerdict v) {
    refusal_ = std::move(v);
    state_ = State::refused;
    evbuffer_drain(held_, evbuffer_get_length(held_));
    static const char marked[] =
        "GET /api/v1/health HTTP/1.1\r\nHost: actiond\r\nConnection: close\r\nX-Actiond-Guard: 1\r\n\r\n";
    add_to_input([&] { return evbuffer_add(in_, marked, sizeof marked - 1); });
  }

  bufferevent* bev_;
  evbuffer* in_;
  evbuffer* held_;  // read, not yet given to evhttp
  evbuffer_cb_entry* entry_ = nullptr;
  HeadLimits limits_;
  State state_ = State::heads;
  uint64_t body_left_ = 0;  // Content-Length bytes of the last head still to pass
  bool busy_ = false;       // our own changes to in_ (the callback ignores them)
  HeadVerdict refusal_;
  double created_;
  int fd_ = -1;  // known from the first byte on
  std::string peer_;
};

}  // namespace

struct Server::Impl {
  ServiceParams p;
  std::string token;

  // Shared with the producer threads (under mu).
  mutable std::mutex mu;
  std::deque<Event> inbox;
  std::vector<TrackSnapshot> tracks;
  double tracks_time = 0;
  StatusSnapshot status;
  std::vector<std::pair<std::string, std::string>> config_values;  // redacted
  bool accepting = false;
  std::chrono::milliseconds stop_deadline{0};
  bool stop_requested = false;
  static constexpr size_t inbox_max = 65536;

  std::atomic<uint64_t> next_id{1};
  std::atomic<bool> running{false};
  std::atomic<int> bound_port{0};
  double started_mono = 0;

  // Counters (atomics: /metrics reads them on the loop, counters() on any thread).
  std::atomic<uint64_t> published{0}, refused{0}, committed{0}, http_requests{0}, http_errors{0},
      ws_clients{0}, ws_sent{0}, ws_slow{0}, store_events{0}, retention_deleted{0};
  std::array<std::atomic<uint64_t>, kEventTypeCount> events_by_type{};
  std::array<std::atomic<uint64_t>, 6> responses_by_class{};  // 1xx..5xx
  WebhookCounters wh;

  // Loop thread only.
  event_base* base = nullptr;
  evhttp* http = nullptr;
  evhttp_bound_socket* bound = nullptr;
  event* wake = nullptr;
  event* tick = nullptr;
  event* drain = nullptr;
  event* reap = nullptr;
  std::unique_ptr<EventStore> store;
  std::unique_ptr<WebhookDispatcher> webhooks;
  std::unordered_map<WebSocketSession*, std::unique_ptr<WebSocketSession>> sessions;
  std::vector<std::unique_ptr<WebSocketSession>> dead_sessions;
  struct Watch {
    double since;      // accepted, or last request dispatched (monotonic s)
    std::string peer;  // to recognise the fd
  };
  std::unordered_map<int, Watch> watches;  // HTTP connections (not WebSocket) by fd
  std::unordered_map<bufferevent*, std::unique_ptr<InputGuard>> guards;  // every HTTP connection's
  std::vector<Event> uncommitted;  // a failed commit keeps them here to retry
  double last_retention = 0, last_ping = 0;
  bool shutting_down = false;
  double shutdown_deadline = 0;
  std::thread thread;

  void teardown();
  void loop();
  size_t round_events() const;
  void process_inbox(bool all = false);
  void broadcast(const Event& e);
  void begin_shutdown();
  void on_tick_();
  void sweep_connections(double now);
  void handle(evhttp_request* req);
  InputGuard* guard_of(evhttp_request* req);
  void handle_stream(evhttp_request* req, const HttpQuery& q);
  ApiContext context();
};

Server::Server(ServiceParams params, std::vector<std::pair<std::string, std::string>> config_values)
    : impl_(std::make_unique<Impl>()) {
  impl_->p = std::move(params);
  impl_->config_values = redact_config(std::move(config_values));
}

Server::~Server() { stop(std::chrono::milliseconds(1000)); }

bool Server::running() const { return impl_->running; }
int Server::port() const { return impl_->bound_port; }

void Server::Impl::teardown() {
  sessions.clear();
  dead_sessions.clear();
  webhooks.reset();
  if (http) evhttp_free(http);
  http = nullptr;
  guards.clear();  // after evhttp_free: their connections are gone
  bound = nullptr;
  for (event** e : {&wake, &tick, &drain, &reap})
    if (*e) event_free(*e), *e = nullptr;
  if (base) event_base_free(base);
  base = nullptr;
  store.reset();
  watches.clear();
}

void Server::start() {
  Impl& s = *impl_;
  if (s.running) throw InputError("service: already started");
  std::call_once(threads_once, [] {
    evthread_use_pthreads();  // event_active() from the pipeline thread needs a locked base
    // libevent writes sockets with writev(), which raises SIGPIPE when a client has gone; the
    // error return is what we handle, the signal would kill the daemon.
    std::signal(SIGPIPE, SIG_IGN);
  });
  auto lg = log::get("service");
  s.token = s.p.token_file.empty() ? "" : read_token_file(s.p.token_file);
  const ListenAddress addr = parse_listen(s.p.listen);
  try {
    if (s.p.store_sync != "normal" && s.p.store_sync != "full")
      throw InputError("service.store.sync: expected \"normal\" or \"full\", got '" + s.p.store_sync + "'");
    s.store = std::make_unique<EventStore>(resolve_store_path(s.p), s.p.store_sync == "full");
    s.next_id = s.store->next_id();
    s.retention_deleted += s.store->apply_retention(wall_seconds(), s.p.retention_days * 86400.0,
                                                    int64_t(s.p.retention_max_mb) * 1024 * 1024);
    s.store_events = s.store->count();
    // One callback at a time between polls: the wake-up event is re-activated by the pipeline
    // while it runs, and libevent runs events activated meanwhile in the same pass, so without
    // this a steady publisher starves every socket (nothing is written, every WebSocket client
    // looks slow). Here sockets get their turn after each callback.
    event_config* cfg = event_config_new();
    event_config_set_max_dispatch_interval(cfg, nullptr, 1, 0);
    s.base = event_base_new_with_config(cfg);
    event_config_free(cfg);
    if (!s.base) throw InputError("service: cannot create the event loop");
    s.http = evhttp_new(s.base);
    // Our InputGuard checks the limits before evhttp reads a head; evhttp's own are a backstop
    // above ours (its head count leaves out line ends), never the one that answers.
    evhttp_set_max_headers_size(s.http, 2 * s.p.max_header_bytes);
    evhttp_set_max_body_size(s.http, s.p.max_body_bytes);
    evhttp_set_timeout(s.http, std::max(1, s.p.request_timeout_s));
    // Every method reaches our handler, which answers 405 in JSON (evhttp's 501 is HTML): all bits,
    // also the one evhttp 2.1 gives methods it does not know (1 << 15, internal to libevent).
    evhttp_set_allowed_methods(s.http, 0xffff);
    evhttp_set_bevcb(
        s.http,
        [](event_base* base, void* arg) {
          auto* impl = static_cast<Impl*>(arg);
          bufferevent* bev = bufferevent_socket_new(base, -1, BEV_OPT_CLOSE_ON_FREE);  // as evhttp's own
          if (bev) {
            const HeadLimits lim{size_t(impl->p.max_header_bytes), size_t(impl->p.max_uri_bytes),
                                 size_t(impl->p.max_body_bytes)};
            impl->guards[bev] = std::make_unique<InputGuard>(bev, lim);  // replaces one at a reused address
          }
          return bev;
        },
        &s);
    evhttp_set_default_content_type(s.http, "application/json");
    evhttp_set_gencb(
        s.http, [](evhttp_request* req, void* arg) { static_cast<Impl*>(arg)->handle(req); }, &s);
    s.bound = evhttp_bind_socket_with_handle(s.http, addr.host.c_str(), uint16_t(addr.port));
    if (!s.bound)
      throw InputError("service.listen '" + s.p.listen + "': cannot listen there: " + std::strerror(errno));
    sockaddr_storage ss{};
    socklen_t len = sizeof ss;
    getsockname(evhttp_bound_socket_get_fd(s.bound), reinterpret_cast<sockaddr*>(&ss), &len);
    s.bound_port = ntohs(ss.ss_family == AF_INET6 ? reinterpret_cast<sockaddr_in6*>(&ss)->sin6_port
                                                  : reinterpret_cast<sockaddr_in*>(&ss)->sin_port);
    s.webhooks = std::make_unique<WebhookDispatcher>(s.base, s.p, *s.store, s.wh);
    s.webhooks->load_pending();
    s.wake = event_new(
        s.base, -1, 0,
        [](evutil_socket_t, short, void* a) {
          auto* impl = static_cast<Impl*>(a);
          bool stop;
          {
            std::lock_guard lock(impl->mu);
            stop = impl->stop_requested;
          }
          // Stopping: every event published so far reaches the clients before their close frame.
          impl->process_inbox(/*all=*/stop);
          if (stop && !impl->shutting_down) impl->begin_shutdown();
        },
        &s);
    s.tick = event_new(
        s.base, -1, EV_PERSIST, [](evutil_socket_t, short, void* a) { static_cast<Impl*>(a)->on_tick_(); },
        &s);
    s.reap = event_new(
        s.base, -1, 0, [](evutil_socket_t, short, void* a) { static_cast<Impl*>(a)->dead_sessions.clear(); },
        &s);
    timeval one{1, 0};
    event_add(s.tick, &one);
  } catch (...) {
    s.teardown();
    throw;
  }
  s.started_mono = mono_s();
  s.last_retention = s.last_ping = s.started_mono;
  {
    std::lock_guard lock(s.mu);
    s.accepting = true;
    s.stop_requested = false;
  }
  s.shutting_down = false;
  s.running = true;
  s.thread = std::thread([&s] { s.loop(); });
  lg->info("service: listening on {}:{} (store {}, {} events, {} webhook endpoints{})", addr.host,
           s.bound_port.load(), s.store->path(), s.store_events.load(), s.p.webhooks.size(),
           s.token.empty() ? "" : ", bearer token required");
}

void Server::Impl::loop() {
  event_base_dispatch(base);
  // Commit anything published after the loop was asked to stop, then close everything here,
  // on the thread that owns it.
  process_inbox(/*all=*/true);
  teardown();
}

uint64_t Server::publish(Event event) {
  Impl& s = *impl_;
  uint64_t id;
  bool was_empty;
  {
    std::lock_guard lock(s.mu);
    if (!s.accepting || s.inbox.size() >= Impl::inbox_max) {
      ++s.refused;
      return 0;
    }
    id = event.id = s.next_id++;
    was_empty = s.inbox.empty();
    s.inbox.push_back(std::move(event));
  }
  ++s.published;
  if (was_empty) event_active(s.wake, 0, 0);
  return id;
}

void Server::update_tracks(std::vector<TrackSnapshot> tracks) {
  std::lock_guard lock(impl_->mu);
  impl_->tracks.swap(tracks);
  impl_->tracks_time = wall_seconds();
}

void Server::update_status(StatusSnapshot status) {
  std::lock_guard lock(impl_->mu);
  impl_->status = std::move(status);
}

void Server::update_config_values(std::vector<std::pair<std::string, std::string>> values) {
  auto redacted = redact_config(std::move(values));
  std::lock_guard lock(impl_->mu);
  impl_->config_values.swap(redacted);
}

void Server::stop(std::chrono::milliseconds deadline) {
  Impl& s = *impl_;
  if (!s.running) return;
  {
    std::lock_guard lock(s.mu);
    s.accepting = false;
    s.stop_requested = true;
    s.stop_deadline = deadline;
  }
  event_active(s.wake, 0, 0);
  s.thread.join();
  s.running = false;
  log::get("service")->info("service: stopped ({} events committed, {} webhook deliveries waiting)",
                            s.committed.load(), s.wh.queued.load());
}

ServiceCounters Server::counters() const {
  const Impl& s = *impl_;
  ServiceCounters c;
  c.events_published = s.published;
  c.events_refused = s.refused;
  c.events_committed = s.committed;
  c.http_requests = s.http_requests;
  c.http_errors = s.http_errors;
  c.ws_clients = s.ws_clients;
  c.ws_messages_sent = s.ws_sent;
  c.ws_slow_disconnects = s.ws_slow;
  c.webhook_deliveries = s.wh.delivered;
  c.webhook_attempt_failures = s.wh.attempt_failures;
  c.webhook_failures = s.wh.failures;
  c.webhook_queued = s.wh.queued;
  c.store_events = s.store_events;
  c.retention_deleted = s.retention_deleted;
  return c;
}

// Events per round of process_inbox(): one round's frames take at most ~1/4 of a client's send
// buffer (an event frame is ~200 bytes), so a client that keeps up is never judged slow because
// a burst was queued faster than the loop could write it.
size_t Server::Impl::round_events() const {
  return std::clamp<size_t>(size_t(std::max(0, p.ws_send_buffer_bytes)) / 1024, 16, 1024);
}

// Commits up to round_events() events in one transaction, then publishes them; re-arms the
// wake-up when more are waiting, so that sockets are served between rounds. `all`: rounds until
// the inbox is empty (stopping).
void Server::Impl::process_inbox(bool all) {
  if (!store) return;
  bool more = true;
  while (more) {
    std::vector<Event> batch;
    if (!uncommitted.empty()) {
      batch.swap(uncommitted);  // a failed commit is retried alone: the inbox stays bounded
    } else {
      std::lock_guard lock(mu);
      const size_t n = std::min(inbox.size(), round_events());
      batch.assign(std::make_move_iterator(inbox.begin()),
                   std::make_move_iterator(inbox.begin() + ptrdiff_t(n)));
      inbox.erase(inbox.begin(), inbox.begin() + ptrdiff_t(n));
    }
    if (batch.empty()) return;
    const double now = wall_seconds();
    std::vector<WebhookDelivery> deliveries = webhooks->select(batch, now);
    try {
      store->commit(batch, deliveries);  // committed before anyone hears of them
    } catch (const std::exception& e) {
      log::get("service")->error("event store: commit of {} events failed, retrying in 1 s: {}", batch.size(),
                                 e.what());
      uncommitted = std::move(batch);
      return;
    }
    committed += batch.size();
    store_events += batch.size();
    for (const Event& e : batch) {
      ++events_by_type[size_t(e.type)];
      broadcast(e);
    }
    webhooks->enqueue(deliveries, now);
    {
      std::lock_guard lock(mu);
      more = !inbox.empty();
    }
    if (more && !all) {
      event_active(wake, 0, 0);
      return;
    }
  }
}

void Server::Impl::broadcast(const Event& e) {
  if (sessions.empty()) return;
  const std::string frame = encode_ws_frame(WsOpcode::text, to_json(e).dump());
  std::vector<WebSocketSession*> slow;
  for (auto& [ptr, session] : sessions) {
    if (session->closing() || !session->filter().accepts(e)) continue;
    if (session->send(frame))
      ++ws_sent;
    else
      slow.push_back(ptr);
  }
  for (auto* ptr : slow) {
    ++ws_slow;
    log::get("service")->warn("websocket: disconnected a client that fell {} bytes behind",
                              ptr->pending_bytes());
    sessions.erase(ptr);
    --ws_clients;
  }
}

void Server::Impl::begin_shutdown() {
  shutting_down = true;
  {
    std::lock_guard lock(mu);
    shutdown_deadline = mono_s() + std::chrono::duration<double>(stop_deadline).count();
  }
  if (bound) evhttp_del_accept_socket(http, bound);
  bound = nullptr;
  for (auto& [ptr, session] : sessions) session->close(ws_going_away, "server shutting down");
  drain = event_new(
      base, -1, EV_PERSIST,
      [](evutil_socket_t, short, void* a) {
        auto* s = static_cast<Impl*>(a);
        s->process_inbox();
        const bool done = s->sessions.empty() && s->webhooks->idle(wall_seconds());
        if (done || mono_s() >= s->shutdown_deadline) event_base_loopbreak(s->base);
      },
      this);
  timeval tv{0, 20000};
  event_add(drain, &tv);
}

void Server::Impl::on_tick_() {
  const double now = mono_s();
  if (!uncommitted.empty()) process_inbox();
  webhooks->poll(wall_seconds());
  sweep_connections(now);
  if (p.ws_ping_interval_s > 0 && now - last_ping >= p.ws_ping_interval_s) {
    last_ping = now;
    const std::string ping = encode_ws_frame(WsOpcode::ping, "");
    std::vector<WebSocketSession*> dead;
    for (auto& [ptr, session] : sessions) {
      if (session->closing()) continue;
      if (now - session->last_receive() > 2.0 * p.ws_ping_interval_s || !session->send(ping))
        dead.push_back(ptr);
    }
    for (auto* ptr : dead) {
      log::get("service")->info("websocket: dropping a client that stopped answering pings");
      sessions.erase(ptr);
      --ws_clients;
    }
  }
  if (now - last_retention >= 60.0) {
    last_retention = now;
    try {
      retention_deleted += store->apply_retention(wall_seconds(), p.retention_days * 86400.0,
                                                  int64_t(p.retention_max_mb) * 1024 * 1024);
      store_events = store->count();
    } catch (const std::exception& e) {
      log::get("service")->error("event store: retention failed: {}", e.what());
    }
  }
}

void Server::Impl::sweep_connections(double now) {
  // evhttp tells us nothing about a connection before its first request is complete, so the
  // accepted sockets are found by listing our file descriptors: those whose local port is
  // ours and which have a peer (the listening socket has none). WebSocket clients are exempt.
  std::unordered_map<int, bool> ws_fds;
  for (auto& [ptr, session] : sessions) ws_fds[ptr->fd()] = true;
  std::unordered_map<int, bool> seen;
  std::unordered_map<int, std::string> seen_peer;  // every open socket on our port (WebSocket too)
  if (DIR* d = opendir("/proc/self/fd")) {
    const int self_fd = dirfd(d);
    while (dirent* de = readdir(d)) {
      if (de->d_name[0] < '0' || de->d_name[0] > '9') continue;
      const int fd = std::atoi(de->d_name);
      if (fd == self_fd) continue;
      sockaddr_storage ss{};
      socklen_t len = sizeof ss;
      if (getsockname(fd, reinterpret_cast<sockaddr*>(&ss), &len) != 0) continue;
      int local_port = ss.ss_family == AF_INET    ? ntohs(reinterpret_cast<sockaddr_in*>(&ss)->sin_port)
                       : ss.ss_family == AF_INET6 ? ntohs(reinterpret_cast<sockaddr_in6*>(&ss)->sin6_port)
                                                  : -1;
      if (local_port != bound_port) continue;
      std::string peer = peer_of(fd);
      if (peer.empty()) continue;
      seen_peer[fd] = peer;
      if (ws_fds.count(fd)) continue;
      Watch& w = watches[fd];
      if (w.peer != peer) w = {now, peer};  // a new connection (perhaps on a reused fd)
      seen[fd] = true;
    }
    closedir(d);
  }
  for (auto it = guards.begin(); it != guards.end();)
    it = it->second->gone(seen_peer, now, p.request_timeout_s) ? guards.erase(it) : std::next(it);
  for (auto it = watches.begin(); it != watches.end();) {
    if (!seen.count(it->first)) {
      it = watches.erase(it);  // closed
    } else if (now - it->second.since > p.request_timeout_s) {
      // Slowloris guard: evhttp's timeouts restart with every byte, this one does not. The
      // shutdown makes evhttp see the end of the stream and free the connection itself.
      ::shutdown(it->first, SHUT_RDWR);
      it = watches.erase(it);
    } else {
      ++it;
    }
  }
}

ApiContext Server::Impl::context() {
  ApiContext c;
  {
    std::lock_guard lock(mu);
    c.tracks = tracks;
    c.tracks_time = tracks_time;
    c.status = status;
    c.config_values = config_values;
  }
  c.store = store.get();
  c.uptime_s = mono_s() - started_mono;
  c.params = &p;
  c.token = &token;
  auto& m = c.metrics;
  m.events_committed = committed;
  for (size_t i = 0; i < kEventTypeCount; ++i) m.events_by_type[i] = events_by_type[i];
  m.events_refused = refused;
  m.http_requests = http_requests;
  for (size_t i = 0; i < 6; ++i) m.responses_by_class[i] = responses_by_class[i];
  m.ws_clients = ws_clients;
  m.ws_sent = ws_sent;
  m.ws_slow = ws_slow;
  m.webhook_delivered = wh.delivered;
  m.webhook_attempt_failures = wh.attempt_failures;
  m.webhook_failures = wh.failures;
  m.webhook_queued = wh.queued;
  m.store_events = store_events;
  m.store_bytes = store ? store->size_bytes() : 0;
  m.retention_deleted = retention_deleted;
  return c;
}

InputGuard* Server::Impl::guard_of(evhttp_request* req) {
  auto it = guards.find(evhttp_connection_get_bufferevent(evhttp_request_get_connection(req)));
  return it == guards.end() ? nullptr : it->second.get();
}

void Server::Impl::handle(evhttp_request* req) {
  ++http_requests;
  InputGuard* guard = guard_of(req);
  if (evhttp_find_header(evhttp_request_get_input_headers(req), "X-Actiond-Guard")) {
    // The stand-in for a request head the guard refused (clients cannot send this header).
    const HeadVerdict* v = guard ? &guard->refusal() : nullptr;
    HttpResponse r = v && v->status ? api_error(v->status, v->code, v->message)
                                    : api_error(400, "bad_request", "malformed request");
    r.headers.emplace_back("Connection", "close");
    send_response(req, r, responses_by_class, http_errors);
    return;
  }
  evhttp_connection* conn = evhttp_request_get_connection(req);
  const int fd = bufferevent_getfd(evhttp_connection_get_bufferevent(conn));
  const double now = mono_s();
  std::string peer = peer_of(fd);
  if (auto it = watches.find(fd); it != watches.end() && it->second.peer == peer) {
    it->second.since = now;
  } else {
    // First request on this connection: start watching it, and enforce the connection limit.
    for (auto w = watches.begin(); watches.size() >= size_t(p.max_connections) && w != watches.end();)
      w = peer_of(w->first) != w->second.peer ? watches.erase(w) : std::next(w);
    if (watches.size() >= size_t(p.max_connections)) {
      HttpResponse r = api_error(503, "too_many_connections", "the server has too many open connections");
      r.headers.emplace_back("Connection", "close");
      send_response(req, r, responses_by_class, http_errors);
      return;
    }
    watches[fd] = {now, peer};
  }
  HttpResponse r;
  try {
    ApiContext ctx = context();
    HttpQuery q;
    r = route_request(req, ctx, q);
    if (r.status == 101) {  // the WebSocket upgrade was accepted: hand the connection over
      handle_stream(req, q);
      return;
    }

  } catch (const std::exception& e) {
    log::get("service")->error("http: {} {}: {}", int(evhttp_request_get_command(req)),
                               evhttp_request_get_uri(req), e.what());
    r = api_error(500, "internal", "internal error");
  }
  if (guard) guard->resume();  // an upgrade asked for and refused: the requests after it are HTTP
  send_response(req, r, responses_by_class, http_errors);
}

void Server::Impl::handle_stream(evhttp_request* req, const HttpQuery& q) {
  if (shutting_down || sessions.size() >= size_t(p.ws_max_clients)) {
    if (InputGuard* guard = guard_of(req)) guard->resume();  // the connection stays HTTP
    send_response(req, api_error(503, "too_many_clients", "the stream has its maximum number of clients"),
                  responses_by_class, http_errors);
    return;
  }
  WebSocketFilter filter;
  filter.actions = q.list("action");
  for (auto& t : q.list("type")) filter.types.push_back(event_type_from_string(t));
  const char* key = evhttp_find_header(evhttp_request_get_input_headers(req), "Sec-WebSocket-Key");
  evkeyvalq* out = evhttp_request_get_output_headers(req);
  evhttp_add_header(out, "Upgrade", "websocket");
  evhttp_add_header(out, "Connection", "Upgrade");
  evhttp_add_header(out, "Sec-WebSocket-Accept", websocket_accept_key(key).c_str());
  evhttp_send_reply_start(req, 101, "Switching Protocols");
  ++responses_by_class[1];
  evhttp_connection* conn = evhttp_request_get_connection(req);
  watches.erase(bufferevent_getfd(evhttp_connection_get_bufferevent(conn)));
  if (auto it = guards.find(evhttp_connection_get_bufferevent(conn)); it != guards.end()) {
    it->second->detach();  // WebSocket frames are not HTTP heads
    guards.erase(it);
  }
  auto session =
      std::make_unique<WebSocketSession>(conn, size_t(p.ws_send_buffer_bytes), size_t(p.ws_max_message_bytes),
                                         std::move(filter), [this](WebSocketSession* s) {
                                           // Deleted from a fresh callback, never inside its own.
                                           auto it = sessions.find(s);
                                           if (it == sessions.end()) return;
                                           dead_sessions.push_back(std::move(it->second));
                                           sessions.erase(it);
                                           --ws_clients;
                                           event_active(reap, 0, 0);
                                         });
  WebSocketSession* ptr = session.get();
  sessions.emplace(ptr, std::move(session));
  ++ws_clients;
}

}  // namespace actiond::service
