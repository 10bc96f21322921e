#include "actiond/service/request_guard.hpp"

#include "actiond/core/clock.hpp"

#include <event2/buffer.h>
#include <event2/bufferevent.h>

#include <sys/socket.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstring>

namespace actiond::service {

// ---- Request heads, checked before evhttp sees them (RFC 9112 syntax, stricter than evhttp) ----
namespace {

constexpr size_t max_method_bytes = 32;

bool is_tchar(unsigned char c) {  // RFC 9110 token characters
  return std::isalnum(c) || std::strchr("!#$%&'*+-.^_`|~", c) != nullptr;
}

HeadVerdict refuse(int status, const char* code, std::string message) {
  HeadVerdict v;
  v.status = status;
  v.code = code;
  v.message = std::move(message);
  return v;
}
HeadVerdict malformed(const std::string& what) { return refuse(400, "bad_request", "malformed request: " + what); }

// The request line, without its line end; `complete` = its line end has arrived.
HeadVerdict check_request_line(std::string_view line, bool complete, const HeadLimits& lim) {
  size_t i = 0;
  while (i < line.size() && is_tchar(static_cast<unsigned char>(line[i]))) ++i;
  if (i > max_method_bytes) return malformed("the method is not a short token");
  if (i == line.size()) return complete ? malformed("expected METHOD TARGET HTTP/1.1") : HeadVerdict{};
  if (i == 0 || line[i] != ' ') return malformed("the method is not a token followed by one space");
  const size_t t0 = ++i;
  while (i < line.size() && line[i] > 0x20 && line[i] < 0x7f) ++i;
  if (i - t0 > lim.max_uri)
    return refuse(414, "uri_too_long", "the request target is longer than " + std::to_string(lim.max_uri) + " bytes");
  if (i == line.size()) return complete ? malformed("no HTTP version") : HeadVerdict{};
  if (i == t0 || line[i] != ' ') return malformed("the request target has a space or a control character");
  const std::string_view version = line.substr(i + 1), proto = "HTTP/";
  if (!complete) {
    const size_t n = std::min(version.size(), proto.size());
    return version.size() <= 8 && version.substr(0, n) == proto.substr(0, n) ? HeadVerdict{}
                                                                             : malformed("bad HTTP version");
  }
  if (version.size() != 8 || version.substr(0, 5) != proto || !std::isdigit(static_cast<unsigned char>(version[5])) ||
      version[6] != '.' || !std::isdigit(static_cast<unsigned char>(version[7])))
    return malformed("bad HTTP version");
  if (version != "HTTP/1.1" && version != "HTTP/1.0")
    return refuse(505, "http_version_not_supported", "only HTTP/1.0 and HTTP/1.1 are served");
  return {};
}

// Splits off the next line (without CRLF or LF); false when no line end is left.
bool next_line(std::string_view& rest, std::string_view& line) {
  const size_t nl = rest.find('\n');
  if (nl == std::string_view::npos) return false;
  line = rest.substr(0, nl);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  rest.remove_prefix(nl + 1);
  return true;
}

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

HeadVerdict head_too_large(const HeadLimits& lim) {
  return refuse(431, "headers_too_large",
                "the request line and headers are longer than " + std::to_string(lim.max_head) + " bytes");
}

}  // namespace

HeadVerdict check_request_head(std::string_view head, const HeadLimits& lim) {
  std::string_view rest = head, line;
  if (!next_line(rest, line)) return malformed("no line end");
  HeadVerdict v = check_request_line(line, true, lim);
  if (v.status) return v;
  if (head.size() > lim.max_head) return head_too_large(lim);
  bool have_length = false;
  int hosts = 0;
  const bool http11 = line.size() >= 8 && line.substr(line.size() - 8) == "HTTP/1.1";
  while (next_line(rest, line) && !line.empty()) {
    if (line.front() == ' ' || line.front() == '\t') return malformed("folded header line");
    const size_t colon = line.find(':');
    if (colon == std::string_view::npos || colon == 0) return malformed("a header line without a name and ':'");
    const std::string_view name = line.substr(0, colon);
    for (char c : name)
      if (!is_tchar(static_cast<unsigned char>(c))) return malformed("a header name that is not a token");
    std::string_view value = line.substr(colon + 1);
    for (char c : value)
      if ((static_cast<unsigned char>(c) < 0x20 && c != '\t') || c == 0x7f)
        return malformed("a control character in a header value");
    while (!value.empty() && (value.front() == ' ' || value.front() == '\t')) value.remove_prefix(1);
    while (!value.empty() && (value.back() == ' ' || value.back() == '\t')) value.remove_suffix(1);
    if (iequals(name, "Content-Length")) {
      uint64_t n = 0;
      if (value.empty() || value.size() > 18 || value.find_first_not_of("0123456789") != std::string_view::npos)
        return malformed("Content-Length is not a number");
      std::from_chars(value.data(), value.data() + value.size(), n);
      if (have_length && n != v.body_bytes) return malformed("two different Content-Length headers");
      have_length = true;
      v.body_bytes = n;
      if (n > lim.max_body)
        return refuse(413, "body_too_large", "the request body is longer than " + std::to_string(lim.max_body) + " bytes");
    } else if (iequals(name, "Transfer-Encoding")) {
      return refuse(411, "length_required", "request bodies need a Content-Length (the API takes none)");
    } else if (iequals(name, "Expect")) {
      if (!iequals(value, "100-continue"))
        return refuse(417, "expectation_failed", "the only expectation served is 100-continue");
    } else if (iequals(name, "Host")) {
      ++hosts;
    } else if (iequals(name, "Upgrade")) {
      v.upgrade = true;
    } else if (iequals(name, "X-Actiond-Guard")) {
      return malformed("X-Actiond-Guard is reserved");  // marks the server's own error requests
    }
  }
  // RFC 9112 3.2: a server must answer 400 to an HTTP/1.1 request without Host, or with two.
  if (hosts > 1) return malformed("more than one Host header");
  if (http11 && hosts == 0) return malformed("HTTP/1.1 requires a Host header");
  return v;
}

HeadVerdict check_partial_head(std::string_view partial, const HeadLimits& lim) {
  std::string_view rest = partial, line;
  if (!next_line(rest, line)) {
    std::string_view first = partial;
    if (!first.empty() && first.back() == '\r') first.remove_suffix(1);  // its LF is on the way
    const HeadVerdict v = check_request_line(first, false, lim);
    return v.status || partial.size() <= lim.max_head ? v : head_too_large(lim);
  }
  const HeadVerdict v = check_request_line(line, true, lim);
  if (v.status) return v;
  return partial.size() > lim.max_head ? head_too_large(lim) : HeadVerdict{};
}

// ---- InputGuard ----

InputGuard::InputGuard(bufferevent* bev, HeadLimits limits)
    : bev_(bev),
      in_(bufferevent_get_input(bev)),
      held_(evbuffer_new()),
      limits_(limits),
      created_(monotonic_ns() * 1e-9) {
  entry_ = evbuffer_add_cb(in_, &InputGuard::on_change, this);
}

InputGuard::~InputGuard() { evbuffer_free(held_); }

void InputGuard::detach() {
  if (!entry_) return;
  evbuffer_remove_cb_entry(in_, entry_);
  entry_ = nullptr;
  add_to_input([&] { return evbuffer_add_buffer(in_, held_); });
}

void InputGuard::resume() {
  if (state_ != State::hold) return;
  state_ = State::heads;
  scan();
}

bool InputGuard::gone(const std::unordered_map<int, std::string>& live, double now, double timeout_s) const {
  if (fd_ < 0) return now - created_ > timeout_s + 5;  // never sent a byte: the sweep closed it
  auto it = live.find(fd_);
  return it == live.end() || it->second != peer_;
}

void InputGuard::on_change(evbuffer* in, const evbuffer_cb_info* info, void* arg) {
  auto* g = static_cast<InputGuard*>(arg);
  const size_t added = std::min(info->n_added, evbuffer_get_length(in));
  if (g->busy_ || added == 0) return;
  if (g->fd_ < 0) g->fd_ = int(bufferevent_getfd(g->bev_)), g->peer_ = peer_of(g->fd_);
  // The bytes just read are the last n_added of the buffer: move them aside.
  g->busy_ = true;
  evbuffer* front = evbuffer_new();
  evbuffer_remove_buffer(in, front, evbuffer_get_length(in) - added);
  evbuffer_add_buffer(g->held_, in);
  evbuffer_add_buffer(in, front);
  evbuffer_free(front);
  g->busy_ = false;
  g->scan();
}

template <class Add>
int InputGuard::add_to_input(Add add) {
  busy_ = true;
  evbuffer_unfreeze(in_, 0);
  const int r = add();
  evbuffer_freeze(in_, 0);
  busy_ = false;
  return r;
}

bool InputGuard::release(size_t n) {
  return add_to_input([&] { return evbuffer_remove_buffer(held_, in_, n); }) == int(n);
}

void InputGuard::scan() {
  while (size_t len = evbuffer_get_length(held_)) {
    if (state_ == State::refused) {
      evbuffer_drain(held_, len);
      return;
    }
    if (state_ == State::hold) {
      // The handler decides soon; a client that floods meanwhile is refused.
      if (len > limits_.max_head + limits_.max_body)
        refuse({413, "body_too_large", "too much data sent before the upgrade was answered"});
      return;
    }
    if (body_left_ > 0) {
      const size_t n = size_t(std::min<uint64_t>(body_left_, len));
      if (!release(n)) return;
      body_left_ -= n;
      continue;
    }
    const size_t avail = std::min(len, limits_.max_head + 1);
    const std::string_view part(reinterpret_cast<const char*>(evbuffer_pullup(held_, ssize_t(avail))), avail);
    const size_t end = head_end(part);
    if (end == std::string_view::npos) {
      HeadVerdict v = check_partial_head(part, limits_);
      if (v.status) refuse(std::move(v));
      return;
    }
    HeadVerdict v = check_request_head(part.substr(0, end), limits_);
    if (v.status) return refuse(std::move(v));
    if (!release(end)) return;
    body_left_ = v.body_bytes;
    if (v.upgrade) state_ = State::hold;
  }
}

size_t InputGuard::head_end(std::string_view s) {
  for (size_t pos = 0, nl; (nl = s.find('\n', pos)) != std::string_view::npos; pos = nl + 1)
    if (nl == pos || (nl == pos + 1 && s[pos] == '\r')) return nl + 1;
  return std::string_view::npos;
}

void InputGuard::refuse(HeadVerdict v) {
  refusal_ = std::move(v);
  state_ = State::refused;
  evbuffer_drain(held_, evbuffer_get_length(held_));
  static const char marked[] =
      "GET /api/v1/health HTTP/1.1\r\nHost: actiond\r\nConnection: close\r\nX-Actiond-Guard: 1\r\n\r\n";
  add_to_input([&] { return evbuffer_add(in_, marked, sizeof marked - 1); });
}

std::string peer_of(int fd) {
  sockaddr_storage ss{};
  socklen_t len = sizeof ss;
  if (getpeername(fd, reinterpret_cast<sockaddr*>(&ss), &len) != 0) return {};
  return std::string(reinterpret_cast<const char*>(&ss), len);
}

}  // namespace actiond::service
