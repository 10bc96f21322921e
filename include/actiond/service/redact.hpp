#pragma once
// Secrets kept out of what the service shows (GET /config).
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace actiond::service {

// GET /config's view of the option values: secrets replaced by "<redacted>".
std::vector<std::pair<std::string, std::string>> redact_config(std::vector<std::pair<std::string, std::string>> values);

// A request target for the log: the value of every query parameter whose name holds "token",
// "secret" or "password" (any case) replaced by "<redacted>".
std::string redact_uri(std::string_view uri);

}  // namespace actiond::service
