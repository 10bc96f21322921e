#pragma once
// Parameters of the flow module, loaded from the [flow] section of the config file
// (bound in src/app/options_flow.cpp; defaults here are the shipped defaults).

namespace actiond::flow {

struct FlowParams {};

}  // namespace actiond::flow
