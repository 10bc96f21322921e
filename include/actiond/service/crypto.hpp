#pragma once
// The few primitives the service needs, on OpenSSL 3: base64 (RFC 4648, with padding), SHA-1
// (WebSocket handshake, RFC 6455 4.2.2) and HMAC-SHA256 (webhook signatures).
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace actiond::service {

std::string base64_encode(std::string_view bytes);
// nullopt when `text` is not valid padded base64.
std::optional<std::string> base64_decode(std::string_view text);
std::array<uint8_t, 20> sha1(std::string_view bytes);
std::array<uint8_t, 32> hmac_sha256(std::string_view key, std::string_view message);
// Compares in time independent of where the inputs differ (tokens, signatures).
bool constant_time_equal(std::string_view a, std::string_view b);

}  // namespace actiond::service
