#include "actiond/core/error.hpp"
#include "actiond/service/listen_address.hpp"
#include "actiond/service/server.hpp"
#include "actiond/service/token_file.hpp"
#include "actiond/service/webhook_dispatcher.hpp"

#include <cstdlib>

// What start() checks of its ServiceParams before it opens anything, and the
// store path they resolve to.
namespace actiond::service {

void check_service_params(const ServiceParams &p) {
  if (!p.token_file.empty())
    read_token_file(p.token_file);
  parse_listen(p.listen);
  if (p.store_sync != "normal" && p.store_sync != "full")
    throw InputError(
        "service.store.sync: expected \"normal\" or \"full\", got '" +
        p.store_sync + "'");
  WebhookDispatcher::check(p);
}

std::string resolve_store_path(const ServiceParams &p) {
  if (!p.store_path.empty())
    return p.store_path;
  // systemd's StateDirectory= sets $STATE_DIRECTORY (a colon-separated list:
  // take the first).
  if (const char *sd = std::getenv("STATE_DIRECTORY"); sd && *sd) {
    std::string dir(sd);
    return dir.substr(0, dir.find(':')) + "/events.db";
  }
  return "actiond-events.db";
}

} // namespace actiond::service
