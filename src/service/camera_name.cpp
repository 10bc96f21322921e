#include "actiond/service/camera_name.hpp"

#include "actiond/core/error.hpp"

#include <unistd.h>

namespace actiond::service {

namespace {
bool name_char(char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-'; }
}  // namespace

std::string default_camera_name() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) return "actiond";
  std::string s;
  for (const char* p = host; *p && s.size() < camera_name_max; ++p) {
    char c = *p >= 'A' && *p <= 'Z' ? char(*p - 'A' + 'a') : *p;
    s += name_char(c) ? c : '-';
  }
  return s.find_first_not_of('-') == std::string::npos ? "actiond" : s;
}

std::string resolve_camera_name(const std::string& configured) {
  if (configured.empty()) return default_camera_name();
  if (configured.size() > camera_name_max)
    throw InputError("name '" + configured + "': at most " + std::to_string(camera_name_max) + " characters");
  for (char c : configured)
    if (!name_char(c))
      throw InputError(
          "name '" + configured +
          "': only lower-case letters, digits, '_' and '-' (it is an MQTT topic level and a metric label)");
  return configured;
}

}  // namespace actiond::service
