#pragma once
// The camera's name: the top-level `name` key of the config. It is in every event, API answer,
// metric label and MQTT topic, so that a fleet's consumers tell the cameras apart.
#include <string>

namespace actiond::service {

// At most this many characters (a topic level, a Prometheus label value, an HA object id).
constexpr size_t camera_name_max = 64;

// The host name lowered and restricted to [a-z0-9_-] (other characters become '-'), cut to
// camera_name_max; "actiond" when that leaves nothing.
std::string default_camera_name();
// `configured` when set (checked: 1..64 characters of [a-z0-9_-], else InputError naming `name`),
// else default_camera_name().
std::string resolve_camera_name(const std::string& configured);

}  // namespace actiond::service
