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
  bufferevent_disable(bev_, EV_READ);
  timeval tv{2, 0};
  bufferevent_set_timeouts(bev_, nullptr, &tv);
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
        break;  // the stream is one-way: discard
      case WsFrameDecoder::Result::control:
        if (s->decoder_.opcode() == WsOpcode::ping) {
          std::string pong = encode_ws_frame(WsOpcode::pong, s->decoder_.payload());
          bufferevent_write(bev, pong.data(), pong.size());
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

void WebSocketSession::on_write(bufferevent*, void* arg) {
  auto* s = static_cast<WebSocketSession*>(arg);
  if (s->closing_) s->gone();  // the close frame is out
}

void WebSocketSession::on_event(bufferevent*, short, void* arg) {
  // EOF, error or our close timeout: the session is over either way.
  static_cast<WebSocketSession*>(arg)->gone();
}

}  // namespace actiond::service
