#pragma once
// Private to src/io: typed values of URI options ("seq:DIR?fps=15"), with errors naming the option.
#include "actiond/core/error.hpp"

#include <charconv>
#include <map>
#include <string>

namespace actiond::io::detail {

inline double uri_number(const std::map<std::string, std::string>& options, const std::string& key, double def,
                         double lo, double hi, const std::string& source) {
  auto it = options.find(key);
  if (it == options.end()) return def;
  double v = 0;
  const std::string& s = it->second;
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || !(v >= lo && v <= hi))
    throw InputError(source + " option " + key + "='" + s + "': expected a number in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
  return v;
}

}  // namespace actiond::io::detail
