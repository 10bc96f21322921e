// libFuzzer target for the WebSocket frame decoder (CMake option ACTIOND_FUZZ, clang): client
// bytes fed in pieces whose sizes come from the input, as a socket delivers them, with the UTF-8
// check that text messages get.
//   ./fuzz_websocket_frame tests/fuzz/corpus/websocket_frame -max_len=16384
#include "actiond/service/websocket_frame.hpp"

#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace actiond::service;
  if (size < 1) return 0;
  const size_t piece = 1 + data[0] % 64;  // bytes per read
  WsFrameDecoder d(4096);
  std::string pending;
  for (size_t off = 1; off < size;) {
    const size_t n = std::min(piece, size - off);
    pending.append(reinterpret_cast<const char*>(data + off), n);
    off += n;
    for (;;) {
      size_t used = 0;
      auto r = d.parse(reinterpret_cast<const uint8_t*>(pending.data()), pending.size(), used);
      if (used > pending.size()) __builtin_trap();
      pending.erase(0, used);
      if (r == WsFrameDecoder::Result::need_more) break;
      if (r == WsFrameDecoder::Result::error) {
        if (d.close_code() < 1000 || d.close_code() > 1011) __builtin_trap();
        return 0;
      }
      if (r == WsFrameDecoder::Result::control && d.payload().size() > 125) __builtin_trap();
      if (r == WsFrameDecoder::Result::message) {
        if (d.payload().size() > 4096) __builtin_trap();
        if (d.opcode() == WsOpcode::text) (void)valid_utf8(d.payload());
      }
    }
  }
  return 0;
}
