#include "actiond/service/listen_address.hpp"

#include "actiond/core/error.hpp"

namespace actiond::service {

ListenAddress parse_listen(const std::string& s) {
  ListenAddress a;
  size_t colon = s.rfind(':');
  if (colon == std::string::npos || colon + 1 >= s.size())
    throw InputError("service.listen '" + s + "': expected HOST:PORT (e.g. \"127.0.0.1:8080\")");
  a.host = s.substr(0, colon);
  if (a.host.size() >= 2 && a.host.front() == '[' && a.host.back() == ']')
    a.host = a.host.substr(1, a.host.size() - 2);
  if (a.host.empty())
    throw InputError("service.listen '" + s + "': no host (use 0.0.0.0 for every interface)");
  const std::string port = s.substr(colon + 1);
  if (port.find_first_not_of("0123456789") != std::string::npos || port.size() > 5 || std::stoi(port) > 65535)
    throw InputError("service.listen '" + s + "': the port must be a number 0..65535");
  a.port = std::stoi(port);
  return a;
}

}  // namespace actiond::service
