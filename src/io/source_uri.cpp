#include "actiond/io/source_uri.hpp"

#include "actiond/core/error.hpp"

#include <filesystem>

namespace actiond::io {
namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

void parse_options(const std::string& uri, const std::string& text, char sep, SourceUri& out) {
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find(sep, pos);
    if (end == std::string::npos) end = text.size();
    std::string kv = text.substr(pos, end - pos);
    size_t eq = kv.find('=');
    if (eq == std::string::npos || eq == 0)
      throw InputError("source URI '" + uri + "': option '" + kv + "' is not key=value");
    out.options[kv.substr(0, eq)] = kv.substr(eq + 1);
    pos = end + 1;
  }
}

}  // namespace

SourceUri parse_source_uri(const std::string& uri) {
  if (uri.empty()) throw InputError("source URI is empty");
  SourceUri out;
  std::string rest = uri;
  if (rest.rfind("synth:", 0) == 0) {
    out.scheme = "synth";
    parse_options(uri, rest.substr(6), ',', out);
    return out;
  }
  if (size_t q = rest.find('?'); q != std::string::npos) {
    parse_options(uri, rest.substr(q + 1), '&', out);
    rest = rest.substr(0, q);
  }
  if (rest.rfind("openni://", 0) == 0) {
    out.scheme = "openni";
    out.target = rest.substr(9);
  } else if (rest.rfind("tum:", 0) == 0) {
    out.scheme = "tum", out.target = rest.substr(4);
  } else if (rest.rfind("seq:", 0) == 0) {
    out.scheme = "seq", out.target = rest.substr(4);
  } else if (ends_with(rest, ".oni")) {
    out.scheme = "oni", out.target = rest;
  } else if (ends_with(rest, ".rgbd")) {
    out.scheme = "rgbd", out.target = rest;
  } else if (ends_with(rest, ".pcd") || std::filesystem::is_directory(rest)) {
    out.scheme = "pcd", out.target = rest;
  } else {
    throw InputError("source URI '" + uri +
                     "': expected openni://[SERIAL|Dummy], FILE.oni, FILE.rgbd, FILE.pcd, a folder of "
                     "PCD files, tum:DIR, seq:DIR or synth:k=v,...");
  }
  if (out.target.empty() && out.scheme != "openni")
    throw InputError("source URI '" + uri + "': no path given");
  return out;
}

}  // namespace actiond::io
