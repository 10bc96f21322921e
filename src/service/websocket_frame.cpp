#include "actiond/service/websocket_frame.hpp"

#include "actiond/service/crypto.hpp"

namespace actiond::service {

std::string websocket_accept_key(std::string_view client_key) {
  static constexpr std::string_view guid = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11";  // RFC 6455 1.3
  std::string s(client_key);
  s += guid;
  auto d = sha1(s);
  return base64_encode(std::string_view(reinterpret_cast<const char*>(d.data()), d.size()));
}

bool valid_websocket_key(std::string_view client_key) {
  auto raw = base64_decode(client_key);
  return raw && raw->size() == 16;
}

std::string encode_ws_frame(WsOpcode op, std::string_view payload) {
  std::string f;
  f.reserve(payload.size() + 10);
  f.push_back(char(0x80 | uint8_t(op)));
  const size_t n = payload.size();
  if (n < 126) {
    f.push_back(char(n));
  } else if (n <= 0xFFFF) {
    f.push_back(char(126));
    f.push_back(char(n >> 8)), f.push_back(char(n & 0xFF));
  } else {
    f.push_back(char(127));
    for (int i = 7; i >= 0; --i) f.push_back(char((uint64_t(n) >> (8 * i)) & 0xFF));
  }
  f.append(payload);
  return f;
}

std::string encode_ws_close(uint16_t code, std::string_view reason) {
  std::string p;
  p.push_back(char(code >> 8)), p.push_back(char(code & 0xFF));
  p.append(reason.substr(0, 123));  // control frames carry at most 125 bytes (RFC 6455 5.5)
  return encode_ws_frame(WsOpcode::close, p);
}

bool valid_utf8(std::string_view s) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const size_t n = s.size();
  for (size_t i = 0; i < n;) {
    const unsigned c = p[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    size_t len;
    unsigned lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (c >= 0xC2 && c <= 0xDF) len = 2;
    else if (c == 0xE0) len = 3, lo = 0xA0;
    else if (c == 0xED) len = 3, hi = 0x9F;  // no UTF-16 surrogates
    else if (c >= 0xE1 && c <= 0xEF) len = 3;
    else if (c == 0xF0) len = 4, lo = 0x90;
    else if (c == 0xF4) len = 4, hi = 0x8F;  // <= U+10FFFF
    else if (c >= 0xF1 && c <= 0xF3) len = 4;
    else return false;
    if (i + len > n) return false;
    if (p[i + 1] < lo || p[i + 1] > hi) return false;
    for (size_t k = 2; k < len; ++k)
      if (p[i + k] < 0x80 || p[i + k] > 0xBF) return false;
    i += len;
  }
  return true;
}

WsFrameDecoder::Result WsFrameDecoder::fail(uint16_t code, std::string text) {
  close_code_ = code;
  error_ = std::move(text);
  return Result::error;
}

WsFrameDecoder::Result WsFrameDecoder::parse(const uint8_t* data, size_t size, size_t& consumed) {
  consumed = 0;
  for (;;) {
    const uint8_t* p = data + consumed;
    const size_t avail = size - consumed;
    if (avail < 2) return Result::need_more;
    const bool fin = p[0] & 0x80;
    if (p[0] & 0x70) return fail(ws_protocol_error, "reserved bits set (no extension was negotiated)");
    const auto op = WsOpcode(p[0] & 0x0F);
    const bool masked = p[1] & 0x80;
    uint64_t len = p[1] & 0x7F;
    size_t header = 2;
    if (len == 126) {
      if (avail < 4) return Result::need_more;
      len = (uint64_t(p[2]) << 8) | p[3];
      header = 4;
    } else if (len == 127) {
      if (avail < 10) return Result::need_more;
      len = 0;
      for (int i = 0; i < 8; ++i) len = (len << 8) | p[2 + i];
      if (len >> 63) return fail(ws_protocol_error, "frame length has the top bit set");
      header = 10;
    }
    if (!masked) return fail(ws_protocol_error, "client frames must be masked (RFC 6455 5.1)");
    const bool control = uint8_t(op) & 0x08;
    switch (op) {
      case WsOpcode::continuation: case WsOpcode::text: case WsOpcode::binary:
      case WsOpcode::close: case WsOpcode::ping: case WsOpcode::pong: break;
      default: return fail(ws_protocol_error, "unknown opcode " + std::to_string(int(op)));
    }
    if (control && (!fin || len > 125)) return fail(ws_protocol_error, "control frames must be final and at most 125 bytes");
    if (!control) {
      if (op == WsOpcode::continuation && message_op_ == WsOpcode::continuation)
        return fail(ws_protocol_error, "continuation frame without a message");
      if (op != WsOpcode::continuation && message_op_ != WsOpcode::continuation)
        return fail(ws_protocol_error, "new message before the previous one ended");
      if (message_.size() + len > max_message_)
        return fail(ws_too_big, "message larger than " + std::to_string(max_message_) + " bytes");
    }
    header += 4;
    if (avail < header + len) return Result::need_more;
    const uint8_t* mask = p + header - 4;
    const uint8_t* body = p + header;
    consumed += header + size_t(len);
    if (control) {
      out_.resize(size_t(len));
      for (size_t i = 0; i < len; ++i) out_[i] = char(body[i] ^ mask[i & 3]);
      opcode_ = op;
      if (op == WsOpcode::close && len == 1) return fail(ws_protocol_error, "close frame with a 1-byte payload");
      return Result::control;
    }
    const size_t old = message_.size();
    message_.resize(old + size_t(len));
    for (size_t i = 0; i < len; ++i) message_[old + i] = char(body[i] ^ mask[i & 3]);
    if (op != WsOpcode::continuation) message_op_ = op;
    if (fin) {
      opcode_ = message_op_;
      out_.swap(message_);
      message_.clear();
      message_op_ = WsOpcode::continuation;
      return Result::message;
    }
  }
}

}  // namespace actiond::service
