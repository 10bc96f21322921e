#include "actiond/service/websocket_session.hpp"

#include "actiond/core/clock.hpp"
#include "actiond/core/log.hpp"

#include <event2/buffer.h>
#include <event2/bufferevent.h>
#include <event2/event.h>
#include <event2/http.h>

#include <sys/socket.h>

#include <algorithm>

namespace actiond::service {

bool WebSocketFilter::accepts(const Event& e) const {
  if (!actions.empty() && std::find(actions.begin(), actions.end(), e.action) == actions.end()) return false;
  if (!types.empty() && std::find(types.begin(), types.end(), e.type) == types.end()) return false;
  return true;
}

static double now_s() { return monotonic_ns() * 1e-9; }

WebSocketSession::WebSocketSession(evhttp_connection* conn, size_t send_limit, size_t max_message,
                                   WebSocketFilter filter, std::function<void(WebSocketSession*)> on_gone)
    : conn_(conn),
      bev_(evhttp_connection_get_bufferevent(conn)),
      send_limit_(send_limit),
      decoder_(max_message),
      filter_(std::move(filter)),
      on_gone_(std::move(on_gone)),
      last_rx_(now_s()) {
  // evhttp's read/write timeouts would cut an idle stream: liveness is our ping instead.
  bufferevent_set_timeouts(bev_, nullptr, nullptr);
  // A small kernel send buffer keeps the bound meaningful: most of what a stalled client has
  // not read stays in our counted buffer instead of in socket memory we cannot see.
  int sndbuf = int(std::min<size_t>(send_limit, 64 * 1024));
  setsockopt(bufferevent_getfd(bev_), SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
  // At most one largest frame is kept unparsed; reading pauses above that.
  bufferevent_setwatermark(bev_, EV_READ, 0, max_message + 14);
  bufferevent_setwatermark(bev_, EV_WRITE, 0, 0);
  bufferevent_setcb(bev_, on_read, on_write, on_event, this);
  bufferevent_enable(bev_, EV_READ | EV_WRITE);
  // Frames the client sent right behind its handshake may already be buffered.
  if (evbuffer_get_length(bufferevent_get_input(bev_))) on_read(bev_, this);
}

WebSocketSession::~WebSocketSession() {
  if (conn_) evhttp_connection_free(conn_);
}

int WebSocketSession::fd() const { return int(bufferevent_getfd(bev_)); }

size_t WebSocketSession::pending_bytes() const { return evbuffer_get_length(bufferevent_get_output(bev_)); }

bool WebSocketSession::send(const std::string& frame) {
  if (closing_) return true;
  // Only the loop writes the buffer out (a socket bufferevent keeps the front of its output
  // frozen, so it cannot be flushed from here); the server keeps each round of events small
  // enough that a client which reads stays far below the limit.
  if (pending_bytes() + frame.size() > send_limit_) return false;
  bufferevent_write(bev_, frame.data(), frame.size());
  return true;
}

void WebSocketSession::close(uint16_t code, const std::string& reason) {
  if (closing_) return;
  closing_ = true;
  std::string f = encode_ws_close(code, reason);
  bufferevent_write(bev_, f.data(), f.size());
  // RFC 6455 7.1.1: once the close frame is out the server half-closes and waits for the client's
  // end, reading and discarding meanwhile (closing the socket on unread input would reset it and
  // could discard the close frame before the client reads it). 2 s at most either way.
  close_deadline_ = now_s() + 2.0;
  timeval tv{2, 0};
  bufferevent_set_timeouts(bev_, &tv, &tv);
}

void WebSocketSession::overflow() {
  if (closing_) return;
  overflowed_ = true;
  if (overflow_counter_) ++*overflow_counter_;
  log::get("service")->warn("websocket: dropping a client that does not read ({} bytes waiting)", pending_bytes());
  // The close frame goes past the bound (a few bytes); the session ends once it is out or 2 s later.
  close(ws_policy, "not reading: send queue over its limit");
}

void WebSocketSession::gone() {
  if (gone_) return;
  gone_ = true;
  on_gone_(this);  // deletes this: touch nothing afterwards
}

void WebSocketSession::on_read(bufferevent* bev, void* arg) {
  auto* s = static_cast<WebSocketSession*>(arg);
  evbuffer* in = bufferevent_get_input(bev);
  s->last_rx_ = now_s();
  if (s->closing_ && s->last_rx_ > s->close_deadline_) {
    s->gone();  // a client that keeps sending after our close frame
    return;
  }
  while (!s->closing_) {
    size_t n = evbuffer_get_length(in);
    if (!n) return;
    const uint8_t* data = evbuffer_pullup(in, ssize_t(n));
    size_t used = 0;
    auto r = s->decoder_.parse(data, n, used);
    evbuffer_drain(in, used);
    switch (r) {
      case WsFrameDecoder::Result::need_more:
        return;
      case WsFrameDecoder::Result::message:
        // The stream is one-way: discard, but a text message must be UTF-8 (RFC 6455 8.1).
        if (s->decoder_.opcode() == WsOpcode::text && !valid_utf8(s->decoder_.payload())) {
          log::get("service")->info("websocket: closing a client: a text message that is not UTF-8");
          s->close(ws_invalid_payload, "text message is not valid UTF-8");
        }
        break;
      case WsFrameDecoder::Result::control:
        if (s->decoder_.opcode() == WsOpcode::ping) {
          // A pong is output like any frame: a client that pings and never reads would otherwise
          // grow its queue without end. Past the bound it is dropped (1008).
          if (!s->send(encode_ws_frame(WsOpcode::pong, s->decoder_.payload()))) s->overflow();
        } else if (s->decoder_.opcode() == WsOpcode::close) {
          const std::string& p = s->decoder_.payload();
          uint16_t code =
              p.size() >= 2 ? uint16_t((uint8_t(p[0]) << 8) | uint8_t(p[1])) : uint16_t(ws_normal);
          s->close(code, "");
        }
        break;
      case WsFrameDecoder::Result::error:
        log::get("service")->info("websocket: closing a client: {}", s->decoder_.error_text());
        s->close(s->decoder_.close_code(), s->decoder_.error_text());
        break;
    }
  }
  evbuffer_drain(in, evbuffer_get_length(in));
}

void WebSocketSession::on_write(bufferevent* bev, void* arg) {
  auto* s = static_cast<WebSocketSession*>(arg);
  if (s->closing_ && !s->half_closed_) {  // the close frame is out: wait for the client's end
    s->half_closed_ = true;
    ::shutdown(bufferevent_getfd(bev), SHUT_WR);
  }
}

void WebSocketSession::on_event(bufferevent*, short, void* arg) {
  // EOF, error or our close timeout: the session is over either way.
  static_cast<WebSocketSession*>(arg)->gone();
}

}  // namespace actiond::service
