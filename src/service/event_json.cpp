#include "actiond/service/event_json.hpp"

#include "actiond/core/error.hpp"

namespace actiond::service {

const char* to_string(EventType t) {
  switch (t) {
    case EventType::track_new: return "track_new";
    case EventType::track_lost: return "track_lost";
    case EventType::action_started: return "action_started";
    case EventType::action_ended: return "action_ended";
    case EventType::person_down: return "person_down";
    case EventType::person_up: return "person_up";
  }
  return "?";
}

EventType event_type_from_string(const std::string& s) {
  for (auto t : kEventTypes)
    if (s == to_string(t)) return t;
  throw InputError("event type: expected track_new, track_lost, action_started, action_ended, person_down or person_up, got '" + s + "'");
}

static nlohmann::json vec(const Eigen::Vector3f& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json to_json(const Event& e) {
  nlohmann::json j;
  j["type"] = to_string(e.type);
  j["id"] = e.id;
  j["track"] = e.track;
  j["action"] = e.action.empty() ? nlohmann::json(nullptr) : nlohmann::json(e.action);
  j["confidence"] = e.confidence;
  j["start_time"] = e.start_time;
  j["end_time"] = e.end_time ? nlohmann::json(*e.end_time) : nlohmann::json(nullptr);
  j["position"] = vec(e.position);
  if (!e.reason.empty()) j["reason"] = e.reason;
  j["snapshot"] = e.has_snapshot || !e.snapshot_png.empty()
                      ? nlohmann::json("/api/v1/events/" + std::to_string(e.id) + "/snapshot.png")
                      : nlohmann::json(nullptr);
  return j;
}

nlohmann::json to_json(const Event& e, const std::string& name) {
  nlohmann::json j = to_json(e);
  if (!name.empty()) j["name"] = name;
  return j;
}

Event event_from_json(const nlohmann::json& j) {
  auto need = [&](const char* k) -> const nlohmann::json& {
    if (!j.is_object() || !j.contains(k)) throw InputError(std::string("event: missing field '") + k + "'");
    return j.at(k);
  };
  Event e;
  try {
    e.type = event_type_from_string(need("type").get<std::string>());
    e.id = need("id").get<uint64_t>();
    e.track = need("track").get<uint64_t>();
    const auto& a = need("action");
    e.action = a.is_null() ? "" : a.get<std::string>();
    e.confidence = need("confidence").get<double>();
    e.start_time = need("start_time").get<double>();
    const auto& et = need("end_time");
    if (!et.is_null()) e.end_time = et.get<double>();
    const auto& p = need("position");
    if (!p.is_array() || p.size() != 3) throw InputError("event: 'position' must be [x, y, z]");
    e.position = {p[0].get<float>(), p[1].get<float>(), p[2].get<float>()};
    e.has_snapshot = j.contains("snapshot") && j.at("snapshot").is_string();
    if (j.contains("reason") && j["reason"].is_string()) e.reason = j["reason"].get<std::string>();
  } catch (const nlohmann::json::exception& ex) {
    throw InputError(std::string("event: ") + ex.what());
  }
  return e;
}

nlohmann::json to_json(const TrackSnapshot& t) {
  return {{"id", t.id},
          {"position", vec(t.position)},
          {"velocity", vec(t.velocity)},
          {"box", {{"min", vec(t.box_min)}, {"max", vec(t.box_max)}}},
          {"action", t.action.empty() ? nlohmann::json(nullptr) : nlohmann::json(t.action)},
          {"confidence", t.confidence},
          {"since", t.since},
          {"first_seen", t.first_seen}};
}

}  // namespace actiond::service
