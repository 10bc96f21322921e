// libFuzzer target for the HTTP request guard (CMake option ACTIOND_FUZZ, clang): the head checks
// that run on every byte a client sends before evhttp parses it, and the redaction of request
// targets for the log. Every prefix length the input names is checked as a partial head too.
//   ./fuzz_http_request_guard tests/fuzz/corpus/http_request_guard -max_len=16384
#include "actiond/service/redact.hpp"
#include "actiond/service/request_guard.hpp"

#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace actiond::service;
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  const HeadLimits lim{1024, 256, 512};
  // As the guard calls them: partial heads while the blank line has not arrived, then the head.
  size_t end = std::string_view::npos;
  for (size_t pos = 0, nl; (nl = all.find('\n', pos)) != std::string_view::npos; pos = nl + 1)
    if (nl == pos || (nl == pos + 1 && all[pos] == '\r')) {
      end = nl + 1;
      break;
    }
  for (size_t cut : {size_t(1), size / 3, size / 2, size - (size ? 1 : 0)}) {
    if (cut > size) continue;
    const HeadVerdict v = check_partial_head(all.substr(0, cut), lim);
    if (v.status && (v.status < 400 || v.status > 505)) __builtin_trap();
  }
  if (end != std::string_view::npos) {
    const HeadVerdict v = check_request_head(all.substr(0, end), lim);
    if (v.status == 0 && v.body_bytes > lim.max_body) __builtin_trap();  // accepted over the limit
    if (v.status && (v.status < 400 || v.status > 505)) __builtin_trap();
  }
  const std::string r = redact_uri(all);
  if (r.size() > size + 16 * (size / 2 + 1)) __builtin_trap();
  return 0;
}
