#pragma once
// Home Assistant MQTT discovery (https://www.home-assistant.io/integrations/mqtt/#mqtt-discovery):
// retained config messages under <discovery_prefix>/<component>/actiond_<name>/<object>/config
// that make one HA device per camera with
//   - a sensor per action: how many people do it now (state: <prefix>/<name>/actions/<action>);
//   - a sensor "people": how many people are tracked (state: the tracks message);
//   - a binary sensor per alert action (e.g. person_down): on while anyone does it;
// every entity available while <prefix>/<name>/availability says "online".
#include "actiond/service/mqtt_params.hpp"
#include "actiond/service/mqtt_topics.hpp"

#include <string>
#include <vector>

namespace actiond::service {

// The config messages for `actions` (alert actions are added when missing).
std::vector<MqttMessage> ha_discovery_messages(const MqttTopics& topics, const MqttParams& p,
                                               const std::vector<std::string>& actions);

}  // namespace actiond::service
