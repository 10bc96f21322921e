#include "actiond/core/log.hpp"
#include "actiond/service/web_view.hpp"
#include "actiond/service/redact.hpp"
#include "server_impl.hpp"

#include <event2/bufferevent.h>
#include <event2/event.h>
#include <event2/http.h>

#include <arpa/inet.h>
#include <dirent.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>
#include <cstdlib>

namespace actiond::service {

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
      if (w.peer != peer) w = {now, peer, false};  // a new connection (perhaps on a reused fd)
      seen[fd] = true;
    }
    closedir(d);
  }
  const double first_timeout = std::min(p.header_timeout_s, p.request_timeout_s);
  for (auto it = guards.begin(); it != guards.end();)
    it = it->second->gone(seen_peer, now, first_timeout) ? guards.erase(it) : std::next(it);
  for (auto it = watches.begin(); it != watches.end();) {
    // A connection that has not completed a request yet gets the (short) header timeout; one
    // that has, request_timeout_s from its last request.
    const double timeout = it->second.requested ? p.request_timeout_s : first_timeout;
    if (!seen.count(it->first)) {
      it = watches.erase(it);  // closed
    } else if (now - it->second.since > timeout) {
      ++header_timeouts;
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
    c.status_age_s = mono_s() - status_mono;
    c.status_from_app = status_mono > 0;
  }
  c.frame = &latest_frame;
  c.model = &model;
  c.monotonic_s = mono_s();
  c.store = store.get();
  c.uptime_s = mono_s() - started_mono;
  c.params = &p;
  c.token = &token;
  c.store_state = store_state;
  c.store_error = store_error;
  if (webhooks) c.webhooks = webhooks->health();
  auto& m = c.metrics;
  m.ws_ping_timeouts = ws_ping_timeouts;
  m.accept_errors = accept_errors;
  m.header_timeouts = header_timeouts;
  m.store_failures = store_failures;
  {
    std::lock_guard lock(mu);
    m.events_waiting = inbox.size() + uncommitted.size();
  }
  for (const auto& w : c.webhooks) m.webhook_disabled += w.state == "disabled";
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
  m.webhook_skipped = wh.skipped_disabled;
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
  auto it = watches.find(fd);
  if (it != watches.end() && it->second.peer == peer && it->second.requested) {
    it->second.since = now;
  } else {
    // First request on this connection: enforce the connection limit, counting only connections
    // that have made a request (idle ones that never sent a byte do not starve real clients; the
    // header timeout closes them soon).
    auto active = [&] {
      size_t n = 0;
      for (auto w = watches.begin(); w != watches.end();) {
        if (!w->second.requested) {
          ++w;
        } else if (peer_of(w->first) != w->second.peer) {
          w = watches.erase(w);
        } else {
          ++n, ++w;
        }
      }
      return n;
    };
    if (active() >= size_t(p.max_connections)) {
      HttpResponse r = api_error(503, "too_many_connections", "the server has too many open connections");
      r.headers.emplace_back("Connection", "close");
      send_response(req, r, responses_by_class, http_errors);
      return;
    }
    watches[fd] = {now, peer, true};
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
    const char* uri = evhttp_request_get_uri(req);
    log::get("service")->error("http: {} {}: {}", int(evhttp_request_get_command(req)),
                               redact_uri(uri ? uri : ""), e.what());
    r = api_error(500, "internal", "internal error");
  }
  if (guard) guard->resume();  // an upgrade asked for and refused: the requests after it are HTTP
  send_response(req, r, responses_by_class, http_errors);
}

}  // namespace actiond::service
