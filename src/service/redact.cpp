#include "actiond/service/redact.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>

namespace actiond::service {

namespace {

// `key = "value"` inside a TOML fragment (e.g. the dump of [[service.webhooks]]): the value
// is replaced, for every key ending in one of `names`.
std::string redact_assignments(std::string v) {
  for (const char* name : {"secret", "token", "password"}) {
    const size_t n = std::strlen(name);
    for (size_t pos = v.find(name); pos != std::string::npos; pos = v.find(name, pos + n)) {
      size_t i = pos + n;
      while (i < v.size() && (v[i] == ' ' || v[i] == '\t')) ++i;
      if (i >= v.size() || v[i] != '=') continue;
      ++i;
      while (i < v.size() && (v[i] == ' ' || v[i] == '\t')) ++i;
      if (i >= v.size() || v[i] != '"') continue;
      size_t close = i + 1;
      while (close < v.size() && v[close] != '"') close += v[close] == '\\' ? 2 : 1;
      if (close >= v.size()) continue;
      v.replace(i, close - i + 1, "\"<redacted>\"");
    }
  }
  return v;
}

std::string redact_whsec(std::string v) {
  for (size_t pos = v.find("whsec_"); pos != std::string::npos; pos = v.find("whsec_", pos + 1)) {
    size_t end = pos + 6;
    while (end < v.size() && (std::isalnum(static_cast<unsigned char>(v[end])) || v[end] == '+' ||
                              v[end] == '/' || v[end] == '='))
      ++end;
    v.replace(pos, end - pos, "<redacted>");
  }
  return v;
}

// scheme://user:password@host -> scheme://<redacted>@host
std::string redact_userinfo(std::string v) {
  for (size_t pos = v.find("://"); pos != std::string::npos; pos = v.find("://", pos + 3)) {
    size_t i = pos + 3, end = i;
    while (end < v.size() && v[end] != '/' && v[end] != '@' && v[end] != '"' &&
           !std::isspace(static_cast<unsigned char>(v[end])))
      ++end;
    if (end < v.size() && v[end] == '@' && end > i) v.replace(i, end - i, "<redacted>");
  }
  return v;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> redact_config(
    std::vector<std::pair<std::string, std::string>> values) {
  for (auto& [k, v] : values) {
    std::string last = k.substr(k.rfind('.') == std::string::npos ? 0 : k.rfind('.') + 1);
    std::transform(last.begin(), last.end(), last.begin(), [](unsigned char c) { return std::tolower(c); });
    // token_file is a path, not a secret; every other *secret*/*token*/*password* key is.
    const bool secret_key = last != "token_file" && (last.find("secret") != std::string::npos ||
                                                     last.find("token") != std::string::npos ||
                                                     last.find("password") != std::string::npos);
    if (secret_key && !v.empty() && v != "\"\"") {
      v = "\"<redacted>\"";
      continue;
    }
    v = redact_userinfo(redact_whsec(redact_assignments(std::move(v))));
  }
  return values;
}

std::string redact_uri(std::string_view uri) {
  const size_t q = uri.find('?');
  if (q == std::string_view::npos) return std::string(uri);
  std::string out(uri.substr(0, q + 1));
  std::string_view rest = uri.substr(q + 1);
  bool first = true;
  while (true) {
    const size_t amp = rest.find('&');
    std::string_view item = rest.substr(0, amp);
    const size_t eq = item.find('=');
    std::string key(item.substr(0, eq));
    std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return std::tolower(c); });
    const bool secret = key.find("token") != std::string::npos || key.find("secret") != std::string::npos ||
                        key.find("password") != std::string::npos;
    out += first ? "" : "&";
    first = false;
    if (secret && eq != std::string_view::npos)
      out += std::string(item.substr(0, eq)) + "=<redacted>";
    else
      out += std::string(item);
    if (amp == std::string_view::npos) break;
    rest = rest.substr(amp + 1);
  }
  return out;
}

}  // namespace actiond::service
