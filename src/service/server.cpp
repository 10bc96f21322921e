#include "actiond/service/server.hpp"

#include "actiond/core/clock.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/service/event_json.hpp"
#include "actiond/service/listen_address.hpp"
#include "actiond/service/redact.hpp"
#include "actiond/service/token_file.hpp"
#include "server_impl.hpp"

#include <event2/buffer.h>
#include <event2/bufferevent.h>
#include <event2/event.h>
#include <event2/http.h>
#include <event2/listener.h>
#include <event2/thread.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>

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

namespace {

std::once_flag threads_once;
std::mutex listeners_mu;
std::unordered_map<evconnlistener*, Server::Impl*> listeners;

void forget_listener(evconnlistener*& l) {
  if (!l) return;
  std::lock_guard lock(listeners_mu);
  listeners.erase(l);
  l = nullptr;
}

}  // namespace

Server::Server(ServiceParams params, std::vector<std::pair<std::string, std::string>> config_values)
    : impl_(std::make_unique<Impl>()) {
  impl_->p = std::move(params);
  impl_->config_values = redact_config(std::move(config_values));
}

Server::~Server() { stop(std::chrono::milliseconds(1000)); }

bool Server::running() const { return impl_->running; }
const Server::PreviousRun& Server::previous_run() const { return impl_->previous; }

void check_service_params(const ServiceParams& p) {
  if (!p.token_file.empty()) read_token_file(p.token_file);
  parse_listen(p.listen);
  if (p.store_sync != "normal" && p.store_sync != "full")
    throw InputError("service.store.sync: expected \"normal\" or \"full\", got '" + p.store_sync + "'");
  WebhookDispatcher::check(p);
}
int Server::port() const { return impl_->bound_port; }

void Server::Impl::teardown() {
  sessions.clear();
  dead_sessions.clear();
  webhooks.reset();
  forget_listener(listener);
  if (http) evhttp_free(http);
  http = nullptr;
  guards.clear();  // after evhttp_free: their connections are gone
  bound = nullptr;
  for (event** e : {&wake, &tick, &drain, &reap, &accept_resume})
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
  check_service_params(s.p);
  s.token = s.p.token_file.empty() ? "" : read_token_file(s.p.token_file);
  const ListenAddress addr = parse_listen(s.p.listen);
  try {
    s.store = std::make_unique<EventStore>(resolve_store_path(s.p), s.p.store_sync == "full");
    if (s.p.store_max_mb > 0) s.store->set_max_bytes(int64_t(s.p.store_max_mb * 1024 * 1024));
    s.next_id = s.store->next_id();
    s.previous.max_track = s.store->max_track();
    s.previous.last_event_time = s.store->last_event_time();
    s.previous.open = s.store->open_events();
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
            // Pipelined requests wait in the input while evhttp answers one at a time: above
            // this the socket is not read (the client's own buffers fill, not ours).
            bufferevent_setwatermark(bev, EV_READ, 0, size_t(std::max(4096, impl->p.http_buffer_bytes)));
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
    // accept() errors (EMFILE, ENFILE, ...): without a callback libevent logs each one and the
    // listener fires again at once, a loop at full CPU. Ours pauses accepting for a moment.
    // (libevent hands the callback the listener's own argument, evhttp's: ours is looked up.)
    s.listener = evhttp_bound_socket_get_listener(s.bound);
    {
      std::lock_guard lock(listeners_mu);
      listeners[s.listener] = &s;
    }
    evconnlistener_set_error_cb(s.listener, [](evconnlistener* l, void*) {
      Impl* impl = nullptr;
      {
        std::lock_guard lock(listeners_mu);
        auto it = listeners.find(l);
        if (it != listeners.end()) impl = it->second;
      }
      if (impl) impl->on_accept_error();
    });
    s.accept_resume = event_new(
        s.base, -1, 0,
        [](evutil_socket_t, short, void* a) {
          auto* impl = static_cast<Impl*>(a);
          if (impl->bound) evconnlistener_enable(impl->listener);
        },
        &s);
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
  impl_->status_mono = mono_s();
}

void Server::update_frame(const FramePicture& picture) { impl_->latest_frame.offer(picture); }

void Server::set_model(ModelInfo model) { impl_->model = std::move(model); }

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
      // A failed commit is retried before anything newer (the inbox stays bounded); a full store
      // retries its oldest half alone, since a batch larger than the room left would never fit.
      std::lock_guard lock(mu);
      const size_t n = store_state == "full" ? std::max<size_t>(1, uncommitted.size() / 2) : uncommitted.size();
      batch.assign(std::make_move_iterator(uncommitted.begin()),
                   std::make_move_iterator(uncommitted.begin() + ptrdiff_t(n)));
      uncommitted.erase(uncommitted.begin(), uncommitted.begin() + ptrdiff_t(n));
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
      store_failed(e.what(), batch);
      std::lock_guard lock(mu);
      uncommitted.insert(uncommitted.begin(), std::make_move_iterator(batch.begin()),
                         std::make_move_iterator(batch.end()));
      return;
    }
    if (store_state != "ok") {
      log::get("service")->info("event store: commits succeed again ({} failed meanwhile)", store_failures.load());
      store_state = "ok";
      store_error.clear();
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

// A failed commit: the state /health reports, a log line at most every 30 s, and on a full store
// (the disk, or service.store.max_mb) room is made at once for `waiting`, the events that failed:
// their pictures are given up (retention gives up the stored ones first too), and retention runs
// down to 90 % of the hard limit less what they need.
void Server::Impl::store_failed(const std::string& what, std::vector<Event>& waiting) {
  ++store_failures;
  const bool full = what.find("full") != std::string::npos;
  store_state = full ? "full" : "failing";
  store_error = what;
  const double now = mono_s();
  if (now - last_store_log >= 30.0) {
    log::get("service")->error("event store: commit of {} events failed ({} failures in all), retrying every second: {}",
                               waiting.size(), store_failures.load(), what);
    last_store_log = now;
  }
  if (!full) return;
  size_t pictures = 0;
  for (Event& e : waiting)
    if (!e.snapshot_png.empty()) std::string().swap(e.snapshot_png), ++pictures;
  if (pictures) log::get("service")->warn("event store full: {} waiting events keep no snapshot", pictures);
  if (now - last_full_retention < 5.0) return;
  last_full_retention = now;
  try {
    int64_t limit = int64_t(p.retention_max_mb) * 1024 * 1024;
    if (p.store_max_mb > 0) {
      const int64_t hard = int64_t(p.store_max_mb * 1024 * 1024);
      const int64_t room = std::max<int64_t>(hard / 10, hard * 9 / 10 - 2048 * int64_t(waiting.size()));
      limit = limit > 0 ? std::min(limit, room) : room;
    }
    retention_deleted += store->apply_retention(wall_seconds(), p.retention_days * 86400.0, limit);
    store_events = store->count();
  } catch (const std::exception& e) {
    log::get("service")->debug("event store: retention on a full store failed: {}", e.what());
  }
}

void Server::Impl::on_accept_error() {
  const int err = EVUTIL_SOCKET_ERROR();
  ++accept_errors;
  if (bound) evconnlistener_disable(listener);
  const int ms = std::max(10, p.accept_pause_ms);
  timeval tv{ms / 1000, (ms % 1000) * 1000};
  event_add(accept_resume, &tv);
  const double now = mono_s();
  if (now - last_accept_log >= 60.0) {
    log::get("service")->error(
        "http: accept() failed: {} ({} failures so far); not accepting for {} ms at a time (raise LimitNOFILE / "
        "ulimit -n, or lower service.max_connections)",
        evutil_socket_error_to_string(err), accept_errors.load(), ms);
    last_accept_log = now;
  }
}

void Server::Impl::broadcast(const Event& e) {
  if (sessions.empty()) return;
  const std::string frame = encode_ws_frame(WsOpcode::text, to_json(e, p.name).dump());
  for (auto& [ptr, session] : sessions) {
    if (session->closing() || !session->filter().accepts(e)) continue;
    if (session->send(frame))
      ++ws_sent;
    else
      session->overflow();  // closed with 1008 and counted
  }
}

void Server::Impl::begin_shutdown() {
  shutting_down = true;
  {
    std::lock_guard lock(mu);
    shutdown_deadline = mono_s() + std::chrono::duration<double>(stop_deadline).count();
  }
  forget_listener(listener);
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
      if (now - session->last_receive() > 2.0 * p.ws_ping_interval_s)
        dead.push_back(ptr);
      else if (!session->send(ping))
        session->overflow();
    }
    for (auto* ptr : dead) {
      log::get("service")->info("websocket: dropping a client that stopped answering pings");
      ++ws_ping_timeouts;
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

}  // namespace actiond::service
