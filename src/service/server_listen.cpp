#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "server_impl.hpp"

#include <event2/bufferevent.h>
#include <event2/event.h>
#include <event2/http.h>
#include <event2/listener.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <mutex>
#include <unordered_map>

// The server's listening socket: evhttp set up with our limits and handler, the
// bind, the port it got, and accept() errors (paused accepting rather than a
// loop at full CPU).
namespace actiond::service {

namespace {

// libevent hands the listener's error callback the listener's own argument,
// which is evhttp's: the server is looked up by its listener.
std::mutex listeners_mu;
std::unordered_map<evconnlistener *, Server::Impl *> listeners;

Server::Impl *server_of(evconnlistener *l) {
  std::lock_guard lock(listeners_mu);
  auto it = listeners.find(l);
  return it == listeners.end() ? nullptr : it->second;
}

// Every HTTP connection's bufferevent, made as evhttp's own, with its
// InputGuard.
bufferevent *new_connection(event_base *base, void *arg) {
  auto *impl = static_cast<Server::Impl *>(arg);
  bufferevent *bev = bufferevent_socket_new(
      base, -1, BEV_OPT_CLOSE_ON_FREE); // as evhttp's own
  if (bev) {
    const HeadLimits lim{size_t(impl->p.max_header_bytes),
                         size_t(impl->p.max_uri_bytes),
                         size_t(impl->p.max_body_bytes)};
    impl->guards[bev] = std::make_unique<InputGuard>(
        bev, lim); // replaces one at a reused address
    // Pipelined requests wait in the input while evhttp answers one at a time:
    // above this the socket is not read (the client's own buffers fill, not
    // ours).
    bufferevent_setwatermark(bev, EV_READ, 0,
                             size_t(std::max(4096, impl->p.http_buffer_bytes)));
  }
  return bev;
}

} // namespace

void Server::Impl::listen(const ListenAddress &addr) {
  http = evhttp_new(base);
  // Our InputGuard checks the limits before evhttp reads a head; evhttp's own
  // are a backstop above ours (its head count leaves out line ends), never the
  // one that answers.
  evhttp_set_max_headers_size(http, 2 * p.max_header_bytes);
  evhttp_set_max_body_size(http, p.max_body_bytes);
  evhttp_set_timeout(http, std::max(1, p.request_timeout_s));
  // Every method reaches our handler, which answers 405 in JSON (evhttp's 501
  // is HTML): all bits, also the one evhttp 2.1 gives methods it does not know
  // (1 << 15, internal to libevent).
  evhttp_set_allowed_methods(http, 0xffff);
  evhttp_set_bevcb(http, new_connection, this);
  evhttp_set_default_content_type(http, "application/json");
  evhttp_set_gencb(
      http,
      [](evhttp_request *req, void *arg) {
        static_cast<Impl *>(arg)->handle(req);
      },
      this);
  bound = evhttp_bind_socket_with_handle(http, addr.host.c_str(),
                                         uint16_t(addr.port));
  if (!bound)
    throw InputError("service.listen '" + p.listen +
                     "': cannot listen there: " + std::strerror(errno));
  // accept() errors (EMFILE, ENFILE, ...): without a callback libevent logs
  // each one and the listener fires again at once, a loop at full CPU. Ours
  // pauses accepting for a moment.
  listener = evhttp_bound_socket_get_listener(bound);
  {
    std::lock_guard lock(listeners_mu);
    listeners[listener] = this;
  }
  evconnlistener_set_error_cb(listener, [](evconnlistener *l, void *) {
    if (Impl *impl = server_of(l))
      impl->on_accept_error();
  });
  accept_resume = event_new(
      base, -1, 0,
      [](evutil_socket_t, short, void *a) {
        auto *impl = static_cast<Impl *>(a);
        if (impl->bound)
          evconnlistener_enable(impl->listener);
      },
      this);
  sockaddr_storage ss{};
  socklen_t len = sizeof ss;
  getsockname(evhttp_bound_socket_get_fd(bound),
              reinterpret_cast<sockaddr *>(&ss), &len);
  bound_port = ntohs(ss.ss_family == AF_INET6
                         ? reinterpret_cast<sockaddr_in6 *>(&ss)->sin6_port
                         : reinterpret_cast<sockaddr_in *>(&ss)->sin_port);
}

void Server::Impl::forget_listener() {
  if (!listener)
    return;
  std::lock_guard lock(listeners_mu);
  listeners.erase(listener);
  listener = nullptr;
}

void Server::Impl::stop_listening() {
  forget_listener();
  if (bound)
    evhttp_del_accept_socket(http, bound);
  bound = nullptr;
}

void Server::Impl::on_accept_error() {
  const int err = EVUTIL_SOCKET_ERROR();
  ++accept_errors;
  if (bound)
    evconnlistener_disable(listener);
  const int ms = std::max(10, p.accept_pause_ms);
  timeval tv{ms / 1000, (ms % 1000) * 1000};
  event_add(accept_resume, &tv);
  const double now = mono_s();
  if (now - last_accept_log >= 60.0) {
    log::get("service")->error(
        "http: accept() failed: {} ({} failures so far); not accepting for {} "
        "ms at a time (raise LimitNOFILE / "
        "ulimit -n, or lower service.max_connections)",
        evutil_socket_error_to_string(err), accept_errors.load(), ms);
    last_accept_log = now;
  }
}

} // namespace actiond::service
