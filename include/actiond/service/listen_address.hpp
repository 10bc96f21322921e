#pragma once
// service.listen: HOST:PORT, with [v6] hosts.
#include <string>

namespace actiond::service {

struct ListenAddress {
  std::string host;
  int port = 0;
};

// Throws InputError naming the text when it is not HOST:PORT with a port 0..65535.
ListenAddress parse_listen(const std::string& s);

}  // namespace actiond::service
