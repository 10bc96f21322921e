#include "actiond/core/clock.hpp"
#include "actiond/core/log.hpp"
#include "server_impl.hpp"

#include <event2/event.h>
#include <event2/http.h>

#include <mutex>

// The server's shutdown: stop() asks the loop to stop; the loop stops
// listening, closes its WebSocket clients with 1001 and keeps committing and
// delivering webhooks until they are done or the deadline passes, then frees
// everything on its own thread (teardown()).
namespace actiond::service {

void Server::stop(std::chrono::milliseconds deadline) {
  Impl &s = *impl_;
  if (!s.running)
    return;
  {
    std::lock_guard lock(s.mu);
    s.accepting = false;
    s.stop_requested = true;
    s.stop_deadline = deadline;
  }
  event_active(s.wake, 0, 0);
  s.thread.join();
  s.running = false;
  log::get("service")->info(
      "service: stopped ({} events committed, {} webhook deliveries waiting)",
      s.committed.load(), s.wh.queued.load());
}

void Server::Impl::begin_shutdown() {
  shutting_down = true;
  {
    std::lock_guard lock(mu);
    shutdown_deadline =
        mono_s() + std::chrono::duration<double>(stop_deadline).count();
  }
  stop_listening();
  for (auto &[ptr, session] : sessions)
    session->close(ws_going_away, "server shutting down");
  drain = event_new(
      base, -1, EV_PERSIST,
      [](evutil_socket_t, short, void *a) {
        auto *s = static_cast<Impl *>(a);
        s->process_inbox();
        const bool done =
            s->sessions.empty() && s->webhooks->idle(wall_seconds());
        if (done || mono_s() >= s->shutdown_deadline)
          event_base_loopbreak(s->base);
      },
      this);
  timeval tv{0, 20000};
  event_add(drain, &tv);
}

void Server::Impl::teardown() {
  sessions.clear();
  dead_sessions.clear();
  webhooks.reset();
  forget_listener();
  if (http)
    evhttp_free(http);
  http = nullptr;
  guards.clear(); // after evhttp_free: their connections are gone
  bound = nullptr;
  for (event **e : {&wake, &tick, &drain, &reap, &accept_resume})
    if (*e)
      event_free(*e), *e = nullptr;
  if (base)
    event_base_free(base);
  base = nullptr;
  store.reset();
  watches.clear();
}

} // namespace actiond::service
