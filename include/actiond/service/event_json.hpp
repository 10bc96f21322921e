#pragma once
// JSON shapes of what the service publishes (REST, WebSocket and webhooks carry the same
// event object): {"type", "id", "track", "action", "confidence", "start_time", "end_time",
// "position"}.
#include "actiond/service/event.hpp"

#include <nlohmann/json.hpp>

namespace actiond::service {

nlohmann::json to_json(const Event& e);
// The same with "name": the camera's (left out when empty).
nlohmann::json to_json(const Event& e, const std::string& name);
// Throws InputError naming the field when the object is not an event.
Event event_from_json(const nlohmann::json& j);
nlohmann::json to_json(const TrackSnapshot& t);

}  // namespace actiond::service
