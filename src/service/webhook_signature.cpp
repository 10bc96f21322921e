#include "actiond/service/webhook_signature.hpp"

#include "actiond/core/error.hpp"
#include "actiond/service/crypto.hpp"

#include <openssl/rand.h>

#include <charconv>

namespace actiond::service {

std::string webhook_secret_key(std::string_view secret) {
  std::string_view b64 = secret;
  if (b64.substr(0, 6) == "whsec_") b64.remove_prefix(6);
  auto key = base64_decode(b64);
  if (!key || key->empty())
    throw InputError("webhook secret: expected \"whsec_\" followed by base64 (e.g. the output of "
                     "`openssl rand -base64 32`), got a value that is not valid base64");
  return *key;
}

static std::string signature_b64(const std::string& key, std::string_view id, std::string_view timestamp,
                                 std::string_view body) {
  std::string msg;
  msg.reserve(id.size() + timestamp.size() + body.size() + 2);
  msg.append(id).append(".").append(timestamp).append(".").append(body);
  auto mac = hmac_sha256(key, msg);
  return base64_encode(std::string_view(reinterpret_cast<const char*>(mac.data()), mac.size()));
}

std::string sign_webhook(std::string_view secret, std::string_view id, int64_t timestamp, std::string_view body) {
  return "v1," + signature_b64(webhook_secret_key(secret), id, std::to_string(timestamp), body);
}

bool verify_webhook(std::string_view secret, std::string_view id, std::string_view timestamp, std::string_view body,
                    std::string_view signature_header, int64_t now, int64_t tolerance_s) {
  int64_t ts = 0;
  auto [end, ec] = std::from_chars(timestamp.data(), timestamp.data() + timestamp.size(), ts);
  if (ec != std::errc() || end != timestamp.data() + timestamp.size()) return false;
  if (ts < now - tolerance_s || ts > now + tolerance_s) return false;
  std::string key;
  try {
    key = webhook_secret_key(secret);
  } catch (const InputError&) {
    return false;
  }
  const std::string expected = signature_b64(key, id, timestamp, body);
  bool ok = false;
  // Several signatures may be sent (key rotation): "v1,abc v1,def".
  while (!signature_header.empty()) {
    size_t sp = signature_header.find(' ');
    std::string_view one = signature_header.substr(0, sp);
    if (one.substr(0, 3) == "v1,") ok |= constant_time_equal(one.substr(3), expected);
    if (sp == std::string_view::npos) break;
    signature_header.remove_prefix(sp + 1);
  }
  return ok;
}

std::string generate_webhook_secret() {
  unsigned char key[32];
  if (RAND_bytes(key, sizeof key) != 1) throw std::runtime_error("RAND_bytes failed");
  return "whsec_" + base64_encode(std::string_view(reinterpret_cast<const char*>(key), sizeof key));
}

}  // namespace actiond::service
