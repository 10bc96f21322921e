#pragma once
// Errors at boundaries (io, config, service): an exception whose message names the file or field
// and what was expected. Hot loops do not throw.
#include <stdexcept>
#include <string>

namespace actiond {

// Bad input from outside: a malformed file, a config typo, a bad URI, a bad request.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace actiond
