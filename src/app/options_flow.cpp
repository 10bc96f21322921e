#include "actiond/app/config.hpp"

namespace actiond::app {

void bind_flow_options(OptionTable& t, flow::FlowParams& p) {
  (void)t, (void)p;
}

}  // namespace actiond::app
