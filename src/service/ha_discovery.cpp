#include "actiond/service/ha_discovery.hpp"

#include "actiond/version.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>

namespace actiond::service {

std::vector<MqttMessage> ha_discovery_messages(const MqttTopics& topics, const MqttParams& p,
                                               const std::vector<std::string>& actions) {
  const std::string node = "actiond_" + topic_level(topics.name);
  const nlohmann::json device = {{"identifiers", {node}},
                                 {"name", "actiond " + topics.name},
                                 {"manufacturer", "actiond"},
                                 {"model", "RGB-D action recognition"},
                                 {"sw_version", kVersion}};
  auto entity = [&](const std::string& object, const std::string& title) {
    return nlohmann::json{{"name", title},
                          {"unique_id", node + "_" + object},
                          {"object_id", node + "_" + object},
                          {"availability_topic", topics.availability()},
                          {"payload_available", "online"},
                          {"payload_not_available", "offline"},
                          {"qos", p.qos},
                          {"device", device}};
  };
  auto config_topic = [&](const char* component, const std::string& object) {
    return p.discovery_prefix + "/" + component + "/" + node + "/" + object + "/config";
  };

  std::vector<MqttMessage> out;
  nlohmann::json people = entity("people", "people");
  people["state_topic"] = topics.tracks();
  people["value_template"] = "{{ value_json.tracks | length }}";
  people["unit_of_measurement"] = "people";
  people["state_class"] = "measurement";
  people["icon"] = "mdi:account-group";
  out.push_back({config_topic("sensor", "people"), people.dump(), true});

  std::vector<std::string> all = actions;
  for (const auto& a : p.alert_actions)
    if (std::find(all.begin(), all.end(), a) == all.end()) all.push_back(a);
  for (const auto& a : all) {
    const std::string object = topic_level(a);
    nlohmann::json s = entity(object, a);
    s["state_topic"] = topics.action(a);
    s["unit_of_measurement"] = "people";
    s["state_class"] = "measurement";
    s["icon"] = "mdi:human";
    out.push_back({config_topic("sensor", object), s.dump(), true});
  }
  for (const auto& a : p.alert_actions) {
    const std::string object = topic_level(a);
    nlohmann::json b = entity(object + "_alert", a + " alert");
    b["state_topic"] = topics.action(a);
    b["value_template"] = "{{ 'ON' if (value | int(0)) > 0 else 'OFF' }}";
    b["payload_on"] = "ON";
    b["payload_off"] = "OFF";
    b["device_class"] = "safety";
    out.push_back({config_topic("binary_sensor", object), b.dump(), true});
  }
  return out;
}

}  // namespace actiond::service
