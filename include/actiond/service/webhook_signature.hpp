#pragma once
// Standard Webhooks signatures (https://www.standardwebhooks.com): the secret is "whsec_" +
// base64 of the key bytes; the signature is "v1," + base64(HMAC-SHA256(key, id "." timestamp "."
// body)), sent in `webhook-signature` beside `webhook-id` and `webhook-timestamp`.
#include <cstdint>
#include <string>
#include <string_view>

namespace actiond::service {

// The key bytes of a "whsec_..." secret (a bare base64 string is accepted too); throws
// InputError naming the problem when it is not valid base64.
std::string webhook_secret_key(std::string_view secret);
// "v1,<base64 signature>".
std::string sign_webhook(std::string_view secret, std::string_view id, int64_t timestamp, std::string_view body);
// True when one of the space-separated signatures in `signature_header` matches and the
// timestamp is within `tolerance_s` of `now` (receivers reject replays this way).
bool verify_webhook(std::string_view secret, std::string_view id, std::string_view timestamp,
                    std::string_view body, std::string_view signature_header, int64_t now,
                    int64_t tolerance_s = 300);
// A fresh random secret "whsec_<base64 of 32 bytes>".
std::string generate_webhook_secret();

}  // namespace actiond::service
