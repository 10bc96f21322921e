#include "actiond/core/log.hpp"
#include "actiond/service/event_json.hpp"
#include "actiond/service/web_view.hpp"
#include "actiond/service/websocket_frame.hpp"
#include "server_impl.hpp"

#include <event2/bufferevent.h>
#include <event2/event.h>
#include <event2/http.h>

#include <string>
#include <vector>

// The server's WebSocket clients (/api/v1/stream): the takeover of an upgraded
// HTTP connection, the broadcast of every committed event to the clients whose
// filter takes it, and the pings that find clients which stopped answering.
namespace actiond::service {

void Server::Impl::handle_stream(evhttp_request *req, const HttpQuery &q) {
  if (shutting_down || sessions.size() >= size_t(p.ws_max_clients)) {
    if (InputGuard *guard = guard_of(req))
      guard->resume(); // the connection stays HTTP
    send_response(req,
                  api_error(503, "too_many_clients",
                            "the stream has its maximum number of clients"),
                  responses_by_class, http_errors);
    return;
  }
  WebSocketFilter filter;
  filter.actions = q.list("action");
  for (auto &t : q.list("type"))
    filter.types.push_back(event_type_from_string(t));
  const char *key = evhttp_find_header(evhttp_request_get_input_headers(req),
                                       "Sec-WebSocket-Key");
  evkeyvalq *out = evhttp_request_get_output_headers(req);
  evhttp_add_header(out, "Upgrade", "websocket");
  evhttp_add_header(out, "Connection", "Upgrade");
  evhttp_add_header(out, "Sec-WebSocket-Accept",
                    websocket_accept_key(key).c_str());
  // A client that offers subprotocols must get one back (browsers fail the
  // connection otherwise).
  const char *offered = evhttp_find_header(
      evhttp_request_get_input_headers(req), "Sec-WebSocket-Protocol");
  if (offered && offers_stream_protocol(offered))
    evhttp_add_header(out, "Sec-WebSocket-Protocol", kStreamProtocol);
  evhttp_send_reply_start(req, 101, "Switching Protocols");
  ++responses_by_class[1];
  evhttp_connection *conn = evhttp_request_get_connection(req);
  watches.erase(bufferevent_getfd(evhttp_connection_get_bufferevent(conn)));
  if (auto it = guards.find(evhttp_connection_get_bufferevent(conn));
      it != guards.end()) {
    it->second->detach(); // WebSocket frames are not HTTP heads
    guards.erase(it);
  }
  auto session = std::make_unique<WebSocketSession>(
      conn, size_t(p.ws_send_buffer_bytes), size_t(p.ws_max_message_bytes),
      std::move(filter), [this](WebSocketSession *s) {
        // Deleted from a fresh callback, never inside its own.
        auto it = sessions.find(s);
        if (it == sessions.end())
          return;
        dead_sessions.push_back(std::move(it->second));
        sessions.erase(it);
        --ws_clients;
        event_active(reap, 0, 0);
      });
  session->set_overflow_counter(&ws_slow);
  WebSocketSession *ptr = session.get();
  sessions.emplace(ptr, std::move(session));
  ++ws_clients;
}

void Server::Impl::broadcast(const Event &e) {
  if (sessions.empty())
    return;
  const std::string frame =
      encode_ws_frame(WsOpcode::text, to_json(e, p.name).dump());
  for (auto &[ptr, session] : sessions) {
    if (session->closing() || !session->filter().accepts(e))
      continue;
    if (session->send(frame))
      ++ws_sent;
    else
      session->overflow(); // closed with 1008 and counted
  }
}

void Server::Impl::ping_clients(double now) {
  const std::string ping = encode_ws_frame(WsOpcode::ping, "");
  std::vector<WebSocketSession *> dead;
  for (auto &[ptr, session] : sessions) {
    if (session->closing())
      continue;
    if (now - session->last_receive() > 2.0 * p.ws_ping_interval_s)
      dead.push_back(ptr);
    else if (!session->send(ping))
      session->overflow();
  }
  for (auto *ptr : dead) {
    log::get("service")->info(
        "websocket: dropping a client that stopped answering pings");
    ++ws_ping_timeouts;
    sessions.erase(ptr);
    --ws_clients;
  }
}

} // namespace actiond::service
