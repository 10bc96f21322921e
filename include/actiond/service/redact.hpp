#pragma once
// Secrets kept out of what the service shows (GET /config).
#include <string>
#include <utility>
#include <vector>

namespace actiond::service {

// GET /config's view of the option values: secrets replaced by "<redacted>".
std::vector<std::pair<std::string, std::string>> redact_config(std::vector<std::pair<std::string, std::string>> values);

}  // namespace actiond::service
