#include "actiond/core/error.hpp"
#include "server_fixture.hpp"

#include <sys/stat.h>

#include <fstream>

using namespace actiond;
using namespace actiond::service;
using actiond::test::eventually;
using actiond::test::http_get;
using actiond::test::json_of;
using actiond::test::raw_request;

TEST_CASE("REST: every endpoint on a real server") {
  auto p = test::loopback_params("rest_endpoints");
  Server server(p, {{"service.listen", "\"127.0.0.1:0\""},
                    {"service.webhooks", "[[service.webhooks]]\nurl = \"https://u:pw@h/x\"\nsecret = \"whsec_abcd\"\n"},
                    {"flow.color_weight", "0.5"}});
  server.start();
  const int port = server.port();
  REQUIRE(port > 0);

  // /health: 503 until the app says the camera delivers.
  auto h = http_get(port, "/api/v1/health");
  CHECK(h.status == 503);
  CHECK(json_of(h)["status"] == "degraded");
  StatusSnapshot st;
  st.camera_state = "connected";
  st.camera_ok = true;
  st.model = "default-v1";
  st.fps = 29.5;
  st.people = 2;
  st.dropped_frames = 7;
  st.stage_latency_s = {{"perception", 0.004}, {"flow", 0.012}};
  server.update_status(st);
  h = http_get(port, "/api/v1/health");
  CHECK(h.status == 200);
  CHECK(h.headers["content-type"] == "application/json");
  auto hj = json_of(h);
  CHECK(hj["camera"] == "connected");
  CHECK(hj["model"] == "default-v1");
  CHECK(hj["fps"].get<double>() == doctest::Approx(29.5));
  CHECK(hj["uptime_s"].get<double>() >= 0.0);

  TrackSnapshot t;
  t.id = 4;
  t.position = {1, 2, 0.9f};
  t.velocity = {0.5f, 0, 0};
  t.box_min = {0.7f, 1.8f, 0};
  t.box_max = {1.3f, 2.2f, 1.8f};
  t.action = "walking";
  t.confidence = 0.8;
  t.since = 1700000001.0;
  TrackSnapshot idle = t;
  idle.id = 5;
  idle.action = "";
  server.update_tracks({t, idle});
  auto tr = json_of(http_get(port, "/api/v1/tracks"));
  REQUIRE(tr["tracks"].size() == 2);
  CHECK(tr["tracks"][0]["id"] == 4);
  CHECK(tr["tracks"][0]["velocity"][0].get<double>() == doctest::Approx(0.5));
  CHECK(tr["tracks"][0]["box"]["max"][2].get<double>() == doctest::Approx(1.8));
  CHECK(tr["tracks"][1]["action"].is_null());
  auto ac = json_of(http_get(port, "/api/v1/actions"));
  REQUIRE(ac["actions"].size() == 1);  // only people with an action
  CHECK(ac["actions"][0]["track"] == 4);
  CHECK(ac["actions"][0]["action"] == "walking");

  // /events: committed events, newest first, filters and a cursor.
  std::vector<uint64_t> ids;
  for (int i = 0; i < 25; ++i) {
    auto e = test::sample_event(i % 2 ? EventType::action_started : EventType::action_ended, uint64_t(i % 4),
                                i % 5 ? "walking" : "pointing", 0.9, 1700000000.0 + i);
    ids.push_back(server.publish(e));
  }
  CHECK(ids.front() > 0);
  CHECK(ids.back() == ids.front() + 24);
  REQUIRE(eventually([&] { return server.counters().events_committed == 25; }));
  auto ev = json_of(http_get(port, "/api/v1/events?limit=10"));
  REQUIRE(ev["events"].size() == 10);
  CHECK(ev["events"][0]["id"] == ids.back());
  CHECK(ev["next_cursor"] == ids[15]);
  auto ev2 = json_of(http_get(port, "/api/v1/events?limit=10&cursor=" + std::to_string(ids[15])));
  CHECK(ev2["events"][0]["id"] == ids[14]);
  auto asc = json_of(http_get(port, "/api/v1/events?order=asc&limit=2"));
  CHECK(asc["events"][0]["id"] == ids[0]);
  auto pointing = json_of(http_get(port, "/api/v1/events?action=pointing&track=0"));
  REQUIRE(pointing["events"].size() == 2);  // i = 0 and 20
  CHECK(pointing["next_cursor"].is_null());
  auto window = json_of(http_get(port, "/api/v1/events?type=action_started&since=1700000003&until=1700000007"));
  CHECK(window["events"].size() == 3);  // i = 3, 5, 7
  CHECK(window["events"][0]["end_time"].is_null());

  // /config: secrets redacted, the rest as given.
  auto cfg = json_of(http_get(port, "/api/v1/config"));
  CHECK(cfg["config"]["flow.color_weight"] == "0.5");
  const std::string hooks = cfg["config"]["service.webhooks"];
  CHECK(hooks.find("whsec_abcd") == std::string::npos);
  CHECK(hooks.find("pw@") == std::string::npos);
  CHECK(hooks.find("secret = \"<redacted>\"") != std::string::npos);

  // /metrics: Prometheus text with the figures above.
  auto m = http_get(port, "/api/v1/metrics");
  CHECK(m.status == 200);
  CHECK(m.headers["content-type"].find("text/plain; version=0.0.4") == 0);
  CHECK(m.body.find("actiond_fps 29.5\n") != std::string::npos);
  CHECK(m.body.find("actiond_dropped_frames_total 7\n") != std::string::npos);
  CHECK(m.body.find("actiond_stage_latency_recent_seconds{stage=\"flow\"} 0.012\n") != std::string::npos);
  CHECK(m.body.find("actiond_events_total{type=\"action_started\"} 12\n") != std::string::npos);
  CHECK(m.body.find("actiond_websocket_clients 0\n") != std::string::npos);
  CHECK(m.body.find("# TYPE actiond_webhook_failures_total counter") != std::string::npos);

  // HEAD: headers only.
  auto head = http_get(port, "/api/v1/health", "", "HEAD");
  CHECK(head.status == 200);
  CHECK(head.body.empty());
  server.stop();
  CHECK_FALSE(server.running());
  CHECK(server.publish(test::sample_event(EventType::track_new, 1, "")) == 0);  // stopped: refused
}

TEST_CASE("REST: the MQTT publisher in /health and /metrics; a broker away for long is a problem") {
  auto p = test::loopback_params("rest_mqtt");
  Server server(p);
  server.start();
  const int port = server.port();
  StatusSnapshot st;
  st.camera_state = "connected";
  st.camera_ok = true;
  server.update_status(st);
  auto hj = json_of(http_get(port, "/api/v1/health"));
  CHECK(hj["mqtt"].is_null());  // [mqtt] off: no block, no metrics
  CHECK(http_get(port, "/metrics").body.find("actiond_mqtt_") == std::string::npos);

  st.mqtt.emplace();
  st.mqtt->connected = false;
  st.mqtt->connects = 1;
  st.mqtt->connect_failures = 4;
  st.mqtt->events_acked = 40;
  st.mqtt->queued = 12;
  st.mqtt->disconnected_s = 5;  // a broker restart: the store queues, nothing to report yet
  server.update_status(st);
  auto h = http_get(port, "/api/v1/health");
  CHECK(h.status == 200);
  hj = json_of(h);
  CHECK(hj["mqtt"]["connected"] == false);
  CHECK(hj["mqtt"]["queued"] == 12);
  CHECK(hj["mqtt"]["acknowledged"] == 40);
  auto m = http_get(port, "/metrics").body;
  CHECK(m.find("actiond_mqtt_connected 0\n") != std::string::npos);
  CHECK(m.find("actiond_mqtt_events_queued 12\n") != std::string::npos);
  CHECK(m.find("actiond_mqtt_connect_failures_total 4\n") != std::string::npos);
  CHECK(m.find("# TYPE actiond_mqtt_events_acked_total counter") != std::string::npos);

  st.mqtt->disconnected_s = 45;
  server.update_status(st);
  h = http_get(port, "/api/v1/health");
  CHECK(h.status == 503);
  const std::string problem = json_of(h)["problems"][0];
  CHECK(problem.find("MQTT broker not connected for 45 s (12 events queued") == 0);

  st.mqtt->connected = true;
  st.mqtt->disconnected_s = 0;
  server.update_status(st);
  CHECK(http_get(port, "/api/v1/health").status == 200);
  CHECK(http_get(port, "/metrics").body.find("actiond_mqtt_connected 1\n") != std::string::npos);
  server.stop();
}

TEST_CASE("REST: errors are JSON with the right status") {
  auto p = test::loopback_params("rest_errors");
  p.max_body_bytes = 64;
  p.max_uri_bytes = 200;
  Server server(p);
  server.start();
  const int port = server.port();
  auto expect = [&](const test::HttpReply& r, int status, const std::string& code) {
    CHECK(r.status == status);
    auto j = json_of(r);
    REQUIRE(j.is_object());
    CHECK(j["error"] == code);
    CHECK(!j["message"].get<std::string>().empty());
  };
  expect(http_get(port, "/nope"), 404, "not_found");
  expect(http_get(port, "/api/v1/nope"), 404, "not_found");
  auto post = http_get(port, "/api/v1/events", "", "POST");
  expect(post, 405, "method_not_allowed");
  CHECK(post.headers["allow"] == "GET, HEAD, OPTIONS");
  expect(http_get(port, "/api/v1/events", "", "DELETE"), 405, "method_not_allowed");
  expect(http_get(port, "/api/v1/events?limit=0"), 400, "bad_request");
  expect(http_get(port, "/api/v1/events?limit=5000"), 400, "bad_request");
  expect(http_get(port, "/api/v1/events?since=yesterday"), 400, "bad_request");
  expect(http_get(port, "/api/v1/events?since=nan"), 400, "bad_request");
  expect(http_get(port, "/api/v1/events?order=sideways"), 400, "bad_request");
  expect(http_get(port, "/api/v1/events?type=exploded"), 400, "bad_request");
  expect(http_get(port, "/api/v1/events?track=-1"), 400, "bad_request");
  expect(http_get(port, "/api/v1/events?since=20&until=10"), 400, "bad_request");
  expect(http_get(port, "/api/v1/events?limit=1&limit=2"), 400, "bad_request");
  auto unknown = http_get(port, "/api/v1/events?colour=red");
  expect(unknown, 400, "bad_request");
  CHECK(json_of(unknown)["message"].get<std::string>().find("colour") != std::string::npos);
  expect(http_get(port, "/api/v1/health?x=1"), 400, "bad_request");
  expect(http_get(port, "/api/v1/events?action=" + std::string(300, 'a')), 414, "uri_too_long");
  expect(http_get(port, "/api/v1/events?" + std::string(150, 'a') + "=1"), 400, "bad_request");
  expect(http_get(port, "/api/v1/stream"), 426, "upgrade_required");
  // A body over the limit is refused before it is read (413), in JSON like every error.
  auto big = raw_request(port, "POST /api/v1/events HTTP/1.1\r\nHost: x\r\nContent-Length: 100000\r\nConnection: close\r\n\r\n" +
                                   std::string(1000, 'x'));
  expect(big, 413, "body_too_large");
  CHECK(server.counters().http_errors == 19);
  auto m = http_get(port, "/api/v1/metrics");
  CHECK(m.body.find("actiond_http_responses_total{code=\"4xx\"}") != std::string::npos);
}

TEST_CASE("REST: bearer token auth, and a world-readable token file is refused") {
  auto dir = test::scratch_dir("rest_auth_token");
  const std::string token_path = (dir / "token").string();
  {
    std::ofstream(token_path) << "s3cret-token-value\n";
  }
  ::chmod(token_path.c_str(), 0644);
  auto p = test::loopback_params("rest_auth");
  p.token_file = token_path;
  {
    Server bad(p);
    CHECK_THROWS_WITH_AS(bad.start(), doctest::Contains("chmod o-rw"), InputError);
  }
  CHECK_THROWS_WITH_AS(read_token_file((dir / "missing").string()), doctest::Contains("missing"), InputError);
  ::chmod(token_path.c_str(), 0600);
  CHECK(read_token_file(token_path) == "s3cret-token-value");
  Server server(p, {{"service.token_file", "\"" + token_path + "\""}});
  server.start();
  const int port = server.port();
  auto none = http_get(port, "/api/v1/tracks");
  CHECK(none.status == 401);
  CHECK(json_of(none)["error"] == "unauthorized");
  CHECK(none.headers["www-authenticate"].find("Bearer") == 0);
  CHECK(http_get(port, "/api/v1/tracks", "Authorization: Bearer wrong\r\n").status == 401);
  CHECK(http_get(port, "/api/v1/tracks", "Authorization: Basic czNjcmV0\r\n").status == 401);
  CHECK(http_get(port, "/api/v1/tracks", "Authorization: Bearer s3cret-token-value\r\n").status == 200);
  // ?access_token= authenticates the stream only (browsers cannot set its headers): elsewhere 401.
  CHECK(http_get(port, "/api/v1/tracks?access_token=s3cret-token-value").status == 401);
  {
    test::WsClient ws(port);
    CHECK(ws.handshake.status == 401);
  }
  {
    test::WsClient ws(port, "/api/v1/stream", "Authorization: Bearer s3cret-token-value\r\n");
    CHECK(ws.handshake.status == 101);
  }
  {
    test::WsClient ws(port, "/api/v1/stream?access_token=s3cret-token-value");
    CHECK(ws.handshake.status == 101);
  }
  // The token file path is shown, never a token.
  auto cfg = json_of(http_get(port, "/api/v1/config", "Authorization: Bearer s3cret-token-value\r\n"));
  CHECK(cfg["config"]["service.token_file"] == "\"" + token_path + "\"");
}

TEST_CASE("REST: no CORS unless configured; configured origins get the headers") {
  auto p = test::loopback_params("rest_cors");
  {
    Server server(p);
    server.start();
    auto r = http_get(server.port(), "/api/v1/tracks", "Origin: https://evil.example\r\n");
    CHECK(r.status == 200);
    CHECK(r.headers.count("access-control-allow-origin") == 0);
    test::WsClient ws(server.port(), "/api/v1/stream", "Origin: https://evil.example\r\n");
    CHECK(ws.handshake.status == 403);  // no cross-site WebSocket hijacking
  }
  p.cors_origins = {"https://dash.example"};
  Server server(p);
  server.start();
  const int port = server.port();
  auto ok = http_get(port, "/api/v1/tracks", "Origin: https://dash.example\r\n");
  CHECK(ok.headers["access-control-allow-origin"] == "https://dash.example");
  CHECK(ok.headers["vary"] == "Origin");
  auto other = http_get(port, "/api/v1/tracks", "Origin: https://evil.example\r\n");
  CHECK(other.headers.count("access-control-allow-origin") == 0);
  auto pre = http_get(port, "/api/v1/events", "Origin: https://dash.example\r\nAccess-Control-Request-Method: GET\r\n", "OPTIONS");
  CHECK(pre.status == 204);
  CHECK(pre.headers["access-control-allow-headers"] == "Authorization");
  CHECK(pre.headers["access-control-allow-origin"] == "https://dash.example");
  test::WsClient ws(port, "/api/v1/stream", "Origin: https://dash.example\r\n");
  CHECK(ws.handshake.status == 101);
}

TEST_CASE("REST: bad listen addresses and a port in use give clear errors") {
  auto p = test::loopback_params("rest_listen");
  p.listen = "localhost";
  CHECK_THROWS_WITH_AS(Server(p).start(), doctest::Contains("HOST:PORT"), InputError);
  p.listen = "127.0.0.1:99999";
  CHECK_THROWS_WITH_AS(Server(p).start(), doctest::Contains("0..65535"), InputError);
  p.listen = "127.0.0.1:0";
  Server a(p);
  a.start();
  auto q = test::loopback_params("rest_listen2");
  q.listen = "127.0.0.1:" + std::to_string(a.port());
  CHECK_THROWS_WITH_AS(Server(q).start(), doctest::Contains("cannot listen"), InputError);
}
