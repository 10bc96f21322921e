#pragma once
// One WebSocket client of /api/v1/stream, on the bufferevent of the evhttp connection that
// carried the upgrade request (libevent 2.1 has no WebSocket API). Loop thread only.
//
// The send side is bounded: a frame that would take the client's pending output past
// `send_limit` bytes is refused and the owner disconnects the client, so memory never grows
// with a client that does not read. Client frames must be masked; pings are answered, a close
// is echoed (a pong counts against the send limit like any frame: a client that pings and never
// reads is closed with 1008), protocol errors close with 1002, oversized messages with 1009 and
// text messages that are not UTF-8 with 1007. Messages from
// the client are read and discarded (the stream is one-way).
#include "actiond/service/event.hpp"
#include "actiond/service/websocket_frame.hpp"

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

struct evhttp_connection;
struct bufferevent;

namespace actiond::service {

struct WebSocketFilter {
  std::vector<std::string> actions;  // events whose action is one of these; empty = all
  std::vector<EventType> types;      // and whose type is one of these; empty = all
  bool accepts(const Event& e) const;
};

class WebSocketSession {
 public:
  // Takes over `conn` (its 101 response is already queued): our callbacks, no timeouts.
  // `on_gone` runs once when the session is over; the owner then deletes it.
  WebSocketSession(evhttp_connection* conn, size_t send_limit, size_t max_message, WebSocketFilter filter,
                   std::function<void(WebSocketSession*)> on_gone);
  ~WebSocketSession();  // frees the evhttp connection (and its socket)
  WebSocketSession(const WebSocketSession&) = delete;
  WebSocketSession& operator=(const WebSocketSession&) = delete;

  // Queues a ready frame; false (nothing queued) when the client is that far behind.
  bool send(const std::string& frame);
  // Sends a close frame and ends the session once it is written (or after 2 s).
  void close(uint16_t code, const std::string& reason);
  bool closing() const { return closing_; }
  // Closes with 1008 because the client's send queue is over its limit (it does not read).
  void overflow();
  bool overflowed() const { return overflowed_; }
  // Counted at once when the client is dropped for not reading (before its close frame is out).
  void set_overflow_counter(std::atomic<uint64_t>* c) { overflow_counter_ = c; }
  size_t pending_bytes() const;
  double last_receive() const { return last_rx_; }  // monotonic seconds
  int fd() const;
  const WebSocketFilter& filter() const { return filter_; }

 private:
  static void on_read(bufferevent* bev, void* arg);
  static void on_write(bufferevent* bev, void* arg);
  static void on_event(bufferevent* bev, short what, void* arg);
  void gone();

  evhttp_connection* conn_;
  bufferevent* bev_;
  size_t send_limit_;
  WsFrameDecoder decoder_;
  WebSocketFilter filter_;
  std::function<void(WebSocketSession*)> on_gone_;
  bool closing_ = false;
  bool gone_ = false;
  bool overflowed_ = false;
  bool half_closed_ = false;
  double close_deadline_ = 0;
  std::atomic<uint64_t>* overflow_counter_ = nullptr;
  double last_rx_ = 0;
};

}  // namespace actiond::service
