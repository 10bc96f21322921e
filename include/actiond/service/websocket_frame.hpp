#pragma once
// RFC 6455 framing without I/O: the handshake's accept key, a frame encoder for server frames
// (never masked, section 5.1) and an incremental decoder for client frames (always masked).
// libevent 2.1 has no WebSocket API; WebSocketSession drives these on a bufferevent.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace actiond::service {

enum class WsOpcode : uint8_t { continuation = 0x0, text = 0x1, binary = 0x2, close = 0x8, ping = 0x9, pong = 0xA };

// Sec-WebSocket-Accept for a client's Sec-WebSocket-Key (RFC 6455 4.2.2 step 5.4).
std::string websocket_accept_key(std::string_view client_key);
// A client key is the base64 of 16 bytes (RFC 6455 4.1).
bool valid_websocket_key(std::string_view client_key);

// One unmasked server frame with FIN set.
std::string encode_ws_frame(WsOpcode op, std::string_view payload);
// A close frame with a status code and a reason (truncated to fit a control frame).
std::string encode_ws_close(uint16_t code, std::string_view reason = {});

// Whether `s` is well-formed UTF-8 (RFC 3629: no overlong forms, no surrogates, <= U+10FFFF).
bool valid_utf8(std::string_view s);

// Close codes (RFC 6455 7.4.1).
enum WsClose : uint16_t {
  ws_normal = 1000, ws_going_away = 1001, ws_protocol_error = 1002, ws_unsupported = 1003,
  ws_invalid_payload = 1007, ws_policy = 1008, ws_too_big = 1009
};

// Reassembles client messages from a byte stream. Feed bytes with parse(); it returns how many
// it consumed (it stops after each complete message or control frame, or when it needs more).
class WsFrameDecoder {
 public:
  explicit WsFrameDecoder(size_t max_message_bytes) : max_message_(max_message_bytes) {}

  enum class Result { need_more, message, control, error };
  // After `message`: opcode() (text or binary) and payload(). After `control`: opcode()
  // (ping, pong, close) and payload(). After `error`: close_code() and error_text().
  Result parse(const uint8_t* data, size_t size, size_t& consumed);

  WsOpcode opcode() const { return opcode_; }
  const std::string& payload() const { return out_; }
  uint16_t close_code() const { return close_code_; }
  const std::string& error_text() const { return error_; }

 private:
  Result fail(uint16_t code, std::string text);
  size_t max_message_;
  std::string message_;       // fragments of the message being reassembled
  WsOpcode message_op_ = WsOpcode::continuation;  // continuation = no message in progress
  std::string out_;
  WsOpcode opcode_ = WsOpcode::text;
  uint16_t close_code_ = 0;
  std::string error_;
};

}  // namespace actiond::service
