#include "actiond/service/crypto.hpp"
#include "actiond/service/websocket_frame.hpp"
#include "test_support.hpp"

#include <vector>

using namespace actiond::service;

namespace {
// A masked client frame.
std::string client_frame(uint8_t first, const std::string& payload) {
  std::string f(1, char(first));
  if (payload.size() < 126) f.push_back(char(0x80 | payload.size()));
  else {
    f.push_back(char(0x80 | 126));
    f.push_back(char(payload.size() >> 8)), f.push_back(char(payload.size() & 0xFF));
  }
  const char key[4] = {'\x12', '\x34', '\x56', '\x78'};
  f.append(key, 4);
  for (size_t i = 0; i < payload.size(); ++i) f.push_back(char(payload[i] ^ key[i & 3]));
  return f;
}
WsFrameDecoder::Result feed(WsFrameDecoder& d, const std::string& bytes, size_t& used) {
  return d.parse(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), used);
}
}  // namespace

TEST_CASE("base64 and SHA-1 match RFC 4648 and FIPS 180 test vectors") {
  CHECK(base64_encode("") == "");
  CHECK(base64_encode("f") == "Zg==");
  CHECK(base64_encode("fo") == "Zm8=");
  CHECK(base64_encode("foobar") == "Zm9vYmFy");
  CHECK(base64_decode("Zm9vYg==").value() == "foob");
  CHECK(base64_decode("Zm9vYmE=").value() == "fooba");
  CHECK_FALSE(base64_decode("Zm9vY").has_value());
  CHECK_FALSE(base64_decode("Zm9v!mFy").has_value());
  auto d = sha1("abc");
  CHECK(base64_encode(std::string(reinterpret_cast<const char*>(d.data()), 20)) == "qZk+NkcGgWq6PiVxeFDCbJzQ2J0=");
}

TEST_CASE("the handshake accept key is the one of RFC 6455 section 1.3") {
  CHECK(websocket_accept_key("dGhlIHNhbXBsZSBub25jZQ==") == "s3pPLMBiTxaQ9kYGzzhZRbK+xOo=");
  CHECK(valid_websocket_key("dGhlIHNhbXBsZSBub25jZQ=="));
  CHECK_FALSE(valid_websocket_key("c2hvcnQ="));  // 5 bytes, not 16
  CHECK_FALSE(valid_websocket_key(""));
}

TEST_CASE("server frames are unmasked with the right length encoding") {
  auto small = encode_ws_frame(WsOpcode::text, "hi");
  CHECK(small == std::string("\x81\x02hi", 4));
  auto mid = encode_ws_frame(WsOpcode::binary, std::string(300, 'x'));
  REQUIRE(mid.size() == 304);
  CHECK(uint8_t(mid[1]) == 126);
  CHECK(((uint8_t(mid[2]) << 8) | uint8_t(mid[3])) == 300);
  auto big = encode_ws_frame(WsOpcode::binary, std::string(70000, 'x'));
  REQUIRE(big.size() == 70010);
  CHECK(uint8_t(big[1]) == 127);
  auto close = encode_ws_close(1001, "bye");
  CHECK(close == std::string("\x88\x05\x03\xe9" "bye", 7));
}

TEST_CASE("the decoder unmasks, reassembles fragments and passes control frames between them") {
  WsFrameDecoder d(1024);
  std::string stream = client_frame(0x01, "hel") + client_frame(0x89, "p") + client_frame(0x80, "lo");
  size_t used = 0;
  // Byte by byte first: nothing is complete until the whole first frame and the ping arrived.
  std::vector<std::pair<WsFrameDecoder::Result, std::string>> got;
  std::string pending;
  for (char c : stream) {
    pending += c;
    for (;;) {
      auto r = feed(d, pending, used);
      pending.erase(0, used);
      if (r == WsFrameDecoder::Result::need_more) break;
      got.emplace_back(r, d.payload());
    }
  }
  REQUIRE(got.size() == 2);
  CHECK(got[0].first == WsFrameDecoder::Result::control);
  CHECK(got[0].second == "p");
  CHECK(got[1].first == WsFrameDecoder::Result::message);
  CHECK(got[1].second == "hello");
  CHECK(d.opcode() == WsOpcode::text);
}

TEST_CASE("the decoder rejects unmasked, oversized and malformed client frames") {
  size_t used = 0;
  {
    WsFrameDecoder d(1024);
    CHECK(feed(d, std::string("\x81\x02hi", 4), used) == WsFrameDecoder::Result::error);
    CHECK(d.close_code() == ws_protocol_error);
    CHECK(d.error_text().find("masked") != std::string::npos);
  }
  {
    WsFrameDecoder d(100);
    // Only the header of a 300-byte frame: refused before its body is buffered.
    std::string head = client_frame(0x81, std::string(300, 'a')).substr(0, 8);
    CHECK(feed(d, head, used) == WsFrameDecoder::Result::error);
    CHECK(d.close_code() == ws_too_big);
  }
  {
    WsFrameDecoder d(100);  // fragments that only together exceed the limit
    std::string s = client_frame(0x01, std::string(60, 'a')) + client_frame(0x00, std::string(60, 'b'));
    CHECK(feed(d, s, used) == WsFrameDecoder::Result::error);
    CHECK(d.close_code() == ws_too_big);
  }
  {
    WsFrameDecoder d(1024);
    CHECK(feed(d, client_frame(0x09, "not final ping"), used) == WsFrameDecoder::Result::error);  // FIN clear
  }
  {
    WsFrameDecoder d(1024);
    CHECK(feed(d, client_frame(0x80, "orphan continuation"), used) == WsFrameDecoder::Result::error);
  }
  {
    WsFrameDecoder d(1024);
    CHECK(feed(d, client_frame(0x83, "opcode 3 is reserved"), used) == WsFrameDecoder::Result::error);
  }
  {
    WsFrameDecoder d(1024);
    CHECK(feed(d, client_frame(0xC1, "RSV1 without extension"), used) == WsFrameDecoder::Result::error);
  }
}
