#pragma once
// docs/configuration.md: the option table as a markdown reference (`actiond
// --print-config-reference`; a test keeps the committed file equal to it).
#include "actiond/app/option_table.hpp"

#include <string>

namespace actiond::app {

// One table per section (key, default, what it does), custom options as TOML examples.
std::string config_reference_markdown(const OptionTable& table);

}  // namespace actiond::app
