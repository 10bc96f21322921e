#pragma once
// The MQTT topics of one camera and what each carries (docs/mqtt.md):
//   <prefix>/<name>/events            every event, the WebSocket's JSON plus "name"; QoS 1, not retained
//   <prefix>/<name>/tracks            the people now (retained, at most tracks_max_hz)
//   <prefix>/<name>/availability      "online" / "offline" (retained; "offline" is also the will)
//   <prefix>/<name>/actions/<action>  how many people are doing <action> now (retained, a number)
#include "actiond/service/event.hpp"

#include <map>
#include <string>
#include <vector>

namespace actiond::service {

// One outgoing message.
struct MqttMessage {
  std::string topic;
  std::string payload;
  bool retain = false;
};

struct MqttTopics {
  std::string prefix;  // topic_prefix, without a trailing '/'
  std::string name;    // the camera's name

  std::string base() const { return prefix + "/" + name; }
  std::string events() const { return base() + "/events"; }
  std::string tracks() const { return base() + "/tracks"; }
  std::string availability() const { return base() + "/availability"; }
  std::string action(const std::string& action) const;
};

// An action's name as one topic level and HA object id: characters outside [A-Za-z0-9_-] become
// '_' (so '+', '#' and '/' can never reach a topic).
std::string topic_level(const std::string& s);

// The event as the WebSocket sends it, with "name" added.
std::string event_payload(const Event& e, const std::string& name);
// {"name", "time", "tracks": [the REST API's track objects]}.
std::string tracks_payload(const std::vector<TrackSnapshot>& tracks, double time, const std::string& name);
// People per action now: every name of `actions` (0 when nobody does it) and every action a track
// is doing.
std::map<std::string, int> action_counts(const std::vector<TrackSnapshot>& tracks,
                                         const std::vector<std::string>& actions);

}  // namespace actiond::service
