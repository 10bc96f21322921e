#pragma once
// Parameters of the service module, loaded from the [service] section of the config file
// (bound in src/app/options_service.cpp; defaults here are the shipped defaults).

namespace actiond::service {

struct ServiceParams {};

}  // namespace actiond::service
