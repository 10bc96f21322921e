#pragma once
// Parameters of the tracking module, loaded from the [tracking] section of the config file
// (bound in src/app/options_tracking.cpp; defaults here are the shipped defaults).

namespace actiond::tracking {

struct TrackingParams {};

}  // namespace actiond::tracking
