#include "actiond/service/event_json.hpp"
#include "actiond/service/http_api.hpp"
#include "actiond/service/webhook_dispatcher.hpp"
#include "test_support.hpp"

#include <nlohmann/json.hpp>

using namespace actiond::service;

TEST_CASE("every prometheus sample gets the camera's name label; comments stay as they are") {
  const std::string text =
      "# HELP actiond_up 1 while the daemon runs\n"
      "# TYPE actiond_up gauge\n"
      "actiond_up 1\n"
      "actiond_events_total{type=\"track_new\"} 3\n"
      "actiond_x{} 2\n";
  CHECK(label_metrics(text, "hall") ==
        "# HELP actiond_up 1 while the daemon runs\n"
        "# TYPE actiond_up gauge\n"
        "actiond_up{name=\"hall\"} 1\n"
        "actiond_events_total{name=\"hall\",type=\"track_new\"} 3\n"
        "actiond_x{name=\"hall\"} 2\n");
}

TEST_CASE("a JSON answer gets a name member; other answers are left alone") {
  HttpResponse r;
  r.body = R"({"status":"ok","count":2})";
  add_camera_name(r, "hall");
  auto j = nlohmann::json::parse(r.body);
  CHECK(j["name"] == "hall");
  CHECK(j["count"] == 2);
  HttpResponse png;
  png.content_type = "image/png";
  png.body = "\x89PNG";
  add_camera_name(png, "hall");
  CHECK(png.body == "\x89PNG");
}

TEST_CASE("events carry the camera's name in the REST, WebSocket and webhook shapes") {
  Event e;
  e.id = 3;
  e.type = EventType::track_new;
  CHECK(to_json(e, "hall")["name"] == "hall");
  CHECK(!to_json(e, "").contains("name"));
  CHECK(nlohmann::json::parse(webhook_body(e, "hall"))["data"]["name"] == "hall");
}
