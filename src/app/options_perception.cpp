#include "actiond/app/config.hpp"

namespace actiond::app {

void bind_perception_options(OptionTable& t, perception::PerceptionParams& p) {
  (void)t, (void)p;
}

}  // namespace actiond::app
