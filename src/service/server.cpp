#include "actiond/service/server.hpp"

#include "actiond/core/clock.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/service/listen_address.hpp"
#include "actiond/service/redact.hpp"
#include "actiond/service/token_file.hpp"
#include "server_impl.hpp"

#include <event2/event.h>
#include <event2/thread.h>

#include <csignal>
#include <mutex>

// Server: its construction, start() (which opens the store, the loop and the
// listening socket in that order), the calls of the producer threads and the
// loop's timer. The rest of the server is in server_listen.cpp,
// server_commit.cpp, server_broadcast.cpp, server_http.cpp and
// server_shutdown.cpp.
namespace actiond::service {

namespace {
std::once_flag threads_once;
} // namespace

Server::Server(ServiceParams params,
               std::vector<std::pair<std::string, std::string>> config_values)
    : impl_(std::make_unique<Impl>()) {
  impl_->p = std::move(params);
  impl_->config_values = redact_config(std::move(config_values));
}

Server::~Server() { stop(std::chrono::milliseconds(1000)); }

bool Server::running() const { return impl_->running; }
const Server::PreviousRun &Server::previous_run() const {
  return impl_->previous;
}
int Server::port() const { return impl_->bound_port; }

void Server::start() {
  Impl &s = *impl_;
  if (s.running)
    throw InputError("service: already started");
  std::call_once(threads_once, [] {
    evthread_use_pthreads(); // event_active() from the pipeline thread needs a
                             // locked base
    // libevent writes sockets with writev(), which raises SIGPIPE when a client
    // has gone; the error return is what we handle, the signal would kill the
    // daemon.
    std::signal(SIGPIPE, SIG_IGN);
  });
  check_service_params(s.p);
  s.token = s.p.token_file.empty() ? "" : read_token_file(s.p.token_file);
  const ListenAddress addr = parse_listen(s.p.listen);
  try {
    s.open_store();
    s.open_loop();
    s.listen(addr);
    s.webhooks =
        std::make_unique<WebhookDispatcher>(s.base, s.p, *s.store, s.wh);
    s.webhooks->load_pending();
    s.add_loop_events();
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
  log::get("service")->info("service: listening on {}:{} (store {}, {} events, "
                            "{} webhook endpoints{})",
                            addr.host, s.bound_port.load(), s.store->path(),
                            s.store_events.load(), s.p.webhooks.size(),
                            s.token.empty() ? "" : ", bearer token required");
}

// One callback at a time between polls: the wake-up event is re-activated by
// the pipeline while it runs, and libevent runs events activated meanwhile in
// the same pass, so without this a steady publisher starves every socket
// (nothing is written, every WebSocket client looks slow). Here sockets get
// their turn after each callback.
void Server::Impl::open_loop() {
  event_config *cfg = event_config_new();
  event_config_set_max_dispatch_interval(cfg, nullptr, 1, 0);
  base = event_base_new_with_config(cfg);
  event_config_free(cfg);
  if (!base)
    throw InputError("service: cannot create the event loop");
}

// The wake-up (publish() and stop()), the one-second tick and the reaping of
// closed sessions.
void Server::Impl::add_loop_events() {
  wake = event_new(
      base, -1, 0,
      [](evutil_socket_t, short, void *a) {
        static_cast<Impl *>(a)->on_wake();
      },
      this);
  tick = event_new(
      base, -1, EV_PERSIST,
      [](evutil_socket_t, short, void *a) {
        static_cast<Impl *>(a)->on_tick_();
      },
      this);
  reap = event_new(
      base, -1, 0,
      [](evutil_socket_t, short, void *a) {
        static_cast<Impl *>(a)->dead_sessions.clear();
      },
      this);
  timeval one{1, 0};
  event_add(tick, &one);
}

void Server::Impl::loop() {
  event_base_dispatch(base);
  // Commit anything published after the loop was asked to stop, then close
  // everything here, on the thread that owns it.
  process_inbox(/*all=*/true);
  teardown();
}

void Server::Impl::on_wake() {
  bool stop;
  {
    std::lock_guard lock(mu);
    stop = stop_requested;
  }
  // Stopping: every event published so far reaches the clients before their
  // close frame.
  process_inbox(/*all=*/stop);
  if (stop && !shutting_down)
    begin_shutdown();
}

void Server::Impl::on_tick_() {
  const double now = mono_s();
  if (!uncommitted.empty())
    process_inbox();
  webhooks->poll(wall_seconds());
  sweep_connections(now);
  if (p.ws_ping_interval_s > 0 && now - last_ping >= p.ws_ping_interval_s) {
    last_ping = now;
    ping_clients(now);
  }
  if (now - last_retention >= 60.0) {
    last_retention = now;
    try {
      apply_retention();
    } catch (const std::exception &e) {
      log::get("service")->error("event store: retention failed: {}", e.what());
    }
  }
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

void Server::update_frame(const FramePicture &picture) {
  impl_->latest_frame.offer(picture);
}

void Server::set_model(ModelInfo model) { impl_->model = std::move(model); }

void Server::update_config_values(
    std::vector<std::pair<std::string, std::string>> values) {
  auto redacted = redact_config(std::move(values));
  std::lock_guard lock(impl_->mu);
  impl_->config_values.swap(redacted);
}

ServiceCounters Server::counters() const {
  const Impl &s = *impl_;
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

} // namespace actiond::service
