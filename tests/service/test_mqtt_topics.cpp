#include "actiond/core/error.hpp"
#include "actiond/service/camera_name.hpp"
#include "actiond/service/event_json.hpp"
#include "actiond/service/event_store.hpp"
#include "actiond/service/ha_discovery.hpp"
#include "actiond/service/mqtt_publisher.hpp"
#include "actiond/service/mqtt_topics.hpp"
#include "test_support.hpp"

#include <sys/stat.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <set>

using namespace actiond;
using namespace actiond::service;

TEST_CASE("mqtt topics are <prefix>/<name>/..., and an action name can never add a level or a wildcard") {
  MqttTopics t{"actiond", "hall-1"};
  CHECK(t.events() == "actiond/hall-1/events");
  CHECK(t.tracks() == "actiond/hall-1/tracks");
  CHECK(t.availability() == "actiond/hall-1/availability");
  CHECK(t.action("hand_waving") == "actiond/hall-1/actions/hand_waving");
  CHECK(t.action("a/b+c#d e") == "actiond/hall-1/actions/a_b_c_d_e");
  CHECK(topic_level("") == "_");
}

TEST_CASE("an mqtt event payload is the WebSocket's event object plus the camera's name") {
  Event e;
  e.id = 42;
  e.type = EventType::action_ended;
  e.track = 7;
  e.action = "pointing";
  e.confidence = 0.75;
  e.start_time = 100.0;
  e.end_time = 103.5;
  auto j = nlohmann::json::parse(event_payload(e, "hall-1"));
  CHECK(j["name"] == "hall-1");
  j.erase("name");
  CHECK(j == to_json(e));
  CHECK(event_from_json(j) == e);
}

TEST_CASE("action counts name every known action, 0 when nobody does it, and actions seen on tracks") {
  std::vector<TrackSnapshot> tracks(3);
  tracks[0].action = "walking";
  tracks[1].action = "walking";
  tracks[2].action = "pointing";
  auto c = action_counts(tracks, {"walking", "sitting_down"});
  CHECK(c == std::map<std::string, int>{{"pointing", 1}, {"sitting_down", 0}, {"walking", 2}});
  auto j = nlohmann::json::parse(tracks_payload(tracks, 12.5, "hall-1"));
  CHECK(j["name"] == "hall-1");
  CHECK(j["time"] == 12.5);
  CHECK(j["tracks"].size() == 3);
}

TEST_CASE("home assistant discovery: one device, a sensor per action, a binary sensor per alert action") {
  MqttTopics t{"site/a", "hall-1"};
  MqttParams p;
  p.alert_actions = {"person_down"};
  auto msgs = ha_discovery_messages(t, p, {"walking", "hand_waving"});
  const std::set<std::string> existing = {t.tracks(), t.availability(), t.action("walking"),
                                          t.action("hand_waving"), t.action("person_down")};
  std::set<std::string> ids, topics;
  int binary = 0;
  for (const auto& m : msgs) {
    CAPTURE(m.topic);
    CHECK(m.retain);
    CHECK(m.topic.rfind("homeassistant/", 0) == 0);
    CHECK(m.topic.find("/actiond_hall-1/") != std::string::npos);
    CHECK(m.topic.size() > 7);
    CHECK(m.topic.substr(m.topic.size() - 7) == "/config");
    auto j = nlohmann::json::parse(m.payload);  // throws (fails the test) when not JSON
    CHECK(existing.count(j["state_topic"].get<std::string>()) == 1);
    CHECK(j["availability_topic"] == t.availability());
    CHECK(j["device"]["identifiers"] == nlohmann::json::array({"actiond_hall-1"}));
    ids.insert(j["unique_id"].get<std::string>());
    topics.insert(m.topic);
    if (m.topic.find("/binary_sensor/") != std::string::npos) {
      ++binary;
      CHECK(j["state_topic"] == t.action("person_down"));
      CHECK(j["payload_on"] == "ON");
      CHECK(j["value_template"].get<std::string>().find("> 0") != std::string::npos);
    }
  }
  CHECK(binary == 1);
  CHECK(ids.size() == msgs.size());
  CHECK(topics.size() == msgs.size());
  CHECK(msgs.size() == 1 + 3 + 1);  // people, three action counts (person_down added), one alert
}

TEST_CASE("the camera name: checked when set, else the host name restricted to [a-z0-9_-]") {
  CHECK(resolve_camera_name("hall-1") == "hall-1");
  CHECK_THROWS_WITH_AS(resolve_camera_name("Hall 1"), doctest::Contains("name 'Hall 1'"), InputError);
  CHECK_THROWS_WITH_AS(resolve_camera_name("a/b"), doctest::Contains("name 'a/b'"), InputError);
  CHECK_THROWS_AS(resolve_camera_name(std::string(65, 'a')), InputError);
  const std::string d = default_camera_name();
  CHECK(!d.empty());
  CHECK(d.size() <= camera_name_max);
  CHECK(resolve_camera_name(d) == d);  // the default passes its own check
}

TEST_CASE("the mqtt cursor lives in the store and survives reopening") {
  auto dir = test::scratch_dir("mqtt_cursor");
  const std::string path = (dir / "events.db").string();
  {
    EventStore s(path);
    CHECK(!s.mqtt_cursor("actiond/a/events"));
    s.set_mqtt_cursor("actiond/a/events", 5);
    s.set_mqtt_cursor("actiond/a/events", 9);
    s.set_mqtt_cursor("actiond/b/events", 2);
  }
  EventStore s(path);
  CHECK(s.mqtt_cursor("actiond/a/events") == 9u);
  CHECK(s.mqtt_cursor("actiond/b/events") == 2u);
}

TEST_CASE("the mqtt client refuses bad settings at start, naming the key") {
  auto dir = test::scratch_dir("mqtt_settings");
  const std::string store = (dir / "events.db").string();
  const std::string pw = (dir / "pw").string();
  std::ofstream(pw) << "secret\n";
  ::chmod(pw.c_str(), 0644);
  MqttParams p;
  p.username = "cam";
  p.password_file = pw;
  CHECK_THROWS_WITH_AS(MqttPublisher(p, "a", store).start(), doctest::Contains("mqtt.password_file"),
                       InputError);
  ::chmod(pw.c_str(), 0600);
  CHECK(read_mqtt_password_file(pw) == "secret");
  MqttParams tls;
  tls.tls_ca_file = (dir / "missing-ca.pem").string();
  CHECK_THROWS_WITH_AS(MqttPublisher(tls, "a", store).start(), doctest::Contains("mqtt.tls.ca_file"),
                       InputError);
  MqttParams half;
  half.tls_ca_file = pw;
  half.tls_cert_file = pw;
  CHECK_THROWS_WITH_AS(MqttPublisher(half, "a", store).start(), doctest::Contains("key_file"), InputError);
  MqttParams wild;
  wild.topic_prefix = "a/#";
  CHECK_THROWS_WITH_AS(MqttPublisher(wild, "a", store).start(), doctest::Contains("mqtt.topic_prefix"),
                       InputError);
}
