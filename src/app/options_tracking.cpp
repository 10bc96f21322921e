#include "actiond/app/config.hpp"

namespace actiond::app {

void bind_tracking_options(OptionTable& t, tracking::TrackingParams& p) {
  (void)t, (void)p;
}

}  // namespace actiond::app
