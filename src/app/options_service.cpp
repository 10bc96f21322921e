#include "actiond/app/config.hpp"

namespace actiond::app {

void bind_service_options(OptionTable& t, service::ServiceParams& p) {
  (void)t, (void)p;
}

}  // namespace actiond::app
