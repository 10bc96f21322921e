#include "actiond/service/mqtt_topics.hpp"

#include "actiond/service/event_json.hpp"

#include <nlohmann/json.hpp>

namespace actiond::service {

std::string MqttTopics::action(const std::string& a) const { return base() + "/actions/" + topic_level(a); }

std::string topic_level(const std::string& s) {
  std::string out = s.empty() ? std::string("_") : s;
  for (char& c : out)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-'))
      c = '_';
  return out;
}

std::string event_payload(const Event& e, const std::string& name) {
  nlohmann::json j = to_json(e);
  j["name"] = name;
  return j.dump();
}

std::string tracks_payload(const std::vector<TrackSnapshot>& tracks, double time, const std::string& name) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& t : tracks) list.push_back(to_json(t));
  return nlohmann::json{{"name", name}, {"time", time}, {"tracks", std::move(list)}}.dump();
}

std::map<std::string, int> action_counts(const std::vector<TrackSnapshot>& tracks,
                                         const std::vector<std::string>& actions) {
  std::map<std::string, int> counts;
  for (const auto& a : actions) counts[a] = 0;
  for (const auto& t : tracks)
    if (!t.action.empty()) ++counts[t.action];
  return counts;
}

}  // namespace actiond::service
