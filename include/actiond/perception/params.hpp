#pragma once
// Parameters of the perception module, loaded from the [perception] section of the config file
// (bound in src/app/options_perception.cpp; defaults here are the shipped defaults).

namespace actiond::perception {

struct PerceptionParams {};

}  // namespace actiond::perception
