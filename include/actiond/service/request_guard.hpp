#pragma once
// The HTTP request guard: every request head is checked before evhttp parses it.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>

struct bufferevent;
struct evbuffer;
struct evbuffer_cb_entry;
struct evbuffer_cb_info;

namespace actiond::service {

// What the server checks in a request head (request line + headers + blank line) before evhttp
// parses it: evhttp 2.1 answers what it cannot take with an HTML page of its own, so every head
// that reaches it must be one it takes, and everything else gets our JSON error.
struct HeadLimits {
  size_t max_head = 8192;  // request line + headers, bytes with their line ends
  size_t max_uri = 2048;   // request target
  size_t max_body = 4096;  // Content-Length
};
struct HeadVerdict {
  int status = 0;  // 0 = acceptable; else the error answer's status, code and message
  std::string code, message;
  uint64_t body_bytes = 0;  // Content-Length (evhttp reads that much body after the head)
  bool upgrade = false;     // asks for a protocol switch (the WebSocket stream)
};
// A complete head: `head` ends with its blank line (CRLF or LF line ends, as evhttp takes).
HeadVerdict check_request_head(std::string_view head, const HeadLimits& limits);
// The start of a head whose blank line has not arrived yet: an error as soon as one is certain
// (a malformed request line, a target or a head already over its limit), else status 0.
HeadVerdict check_partial_head(std::string_view partial, const HeadLimits& limits);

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
  InputGuard(bufferevent* bev, HeadLimits limits);
  // The buffer may be gone with its connection: only held_ is ours to free.
  ~InputGuard();
  InputGuard(const InputGuard&) = delete;
  InputGuard& operator=(const InputGuard&) = delete;

  // The connection became a WebSocket: hand back what is held and stop watching.
  void detach();
  // An upgrade request was answered without the takeover: its connection stays HTTP.
  void resume();
  // The answer to the marked request (status 0 before a refusal).
  const HeadVerdict& refusal() const { return refusal_; }
  // Whether the connection is surely gone (its fd closed or reused), judged from the live fds.
  bool gone(const std::unordered_map<int, std::string>& live, double now, double timeout_s) const;

 private:
  enum class State { heads, hold, refused };

  static void on_change(evbuffer* in, const evbuffer_cb_info* info, void* arg);
  // A socket bufferevent keeps the end of its input frozen except while it reads (only the socket
  // may add there); the guard is part of that input path, also when it releases held bytes from
  // our handler (resume). Returns what `add` returned.
  template <class Add>
  int add_to_input(Add add);
  // Gives evhttp the next `n` held bytes.
  bool release(size_t n);
  void scan();
  // Bytes up to and with the blank line that ends the head at the front of `s`, or npos.
  static size_t head_end(std::string_view s);
  void refuse(HeadVerdict v);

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

// Peer of a socket, to recognise a watched connection's fd after it may have been reused.
std::string peer_of(int fd);

}  // namespace actiond::service
