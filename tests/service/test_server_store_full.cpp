// A full store (issue #24 row 10): commits fail as on a full disk (service.store.max_mb), /health
// says so (503), the metrics count it, the log does not flood, the events wait in memory.
#include "server_fixture.hpp"

using namespace actiond;
using namespace actiond::service;
using actiond::test::eventually;
using actiond::test::http_get;

TEST_CASE("store full: /health is 503 naming it, the metrics count it, the events wait") {
  auto p = test::loopback_params("store_full");
  p.store_max_mb = 0.07;  // ~70 kB: a few pages past the schema
  p.retention_days = 0;
  p.retention_max_mb = 0;
  Server server(p);
  server.start();
  CHECK(http_get(server.port(), "/api/v1/health").status == 503);  // the app has not reported yet
  StatusSnapshot st;
  st.camera_state = "connected";
  st.camera_ok = true;
  server.update_status(st);
  REQUIRE(http_get(server.port(), "/api/v1/health").status == 200);
  // One burst far larger than the store: it cannot be committed.
  const std::string big(2000, 'x');
  for (int i = 0; i < 400; ++i) server.publish(test::sample_event(EventType::action_started, uint64_t(i), big));
  REQUIRE(eventually([&] { return http_get(server.port(), "/api/v1/health").status == 503; }, 5000));
  auto h = test::json_of(http_get(server.port(), "/api/v1/health"));
  CHECK(h["status"] == "degraded");
  CHECK(h["store"]["state"] == "full");
  CHECK(h["store"]["waiting"].get<uint64_t>() > 0);
  bool named = false;
  for (auto& pr : h["problems"]) named |= pr.get<std::string>().find("event store full") != std::string::npos;
  CHECK(named);
  const std::string m = http_get(server.port(), "/metrics").body;
  CHECK(m.find("actiond_store_ok 0\n") != std::string::npos);
  CHECK(m.find("actiond_store_commit_failures_total 0\n") == std::string::npos);
  CHECK(m.find("actiond_healthy 0\n") != std::string::npos);
}

// The 4-minute soak of 2026-12-21 found a livelock: a 0.25 MB store, full, with 248 events and
// their pictures waiting; the whole batch was retried every second and never fit, retention
// stopped at 90 % of the limit, and the events were lost at shutdown. A full store retries its
// oldest half alone, gives up the waiting pictures and makes room for what waits.
TEST_CASE("store full: a waiting burst larger than the room left is committed in the end") {
  auto p = test::loopback_params("store_full_burst");
  p.store_max_mb = 0.25;
  p.retention_days = 0;
  p.retention_max_mb = 0;
  Server server(p);
  server.start();
  const int n = 300;
  for (int i = 0; i < n; ++i) {
    Event e = test::sample_event(EventType::action_started, uint64_t(i), "walking", 0.9, 1700000000.0 + i);
    e.snapshot_png = std::string(20000, 'p');  // 300 x 20 kB: 24 times the store
    server.publish(e);
  }
  REQUIRE(eventually([&] { return server.counters().events_committed == uint64_t(n); }, 30000));
  StatusSnapshot st;
  st.camera_state = "connected";
  st.camera_ok = true;
  server.update_status(st);
  auto h = test::json_of(http_get(server.port(), "/api/v1/health"));
  CHECK(h["store"]["waiting"] == 0);
  CHECK(h["store"]["state"] == "ok");
  // The newest events are kept (retention took the oldest); the store is within its limit.
  auto ev = test::json_of(http_get(server.port(), "/api/v1/events?limit=1"));
  REQUIRE(ev["events"].size() == 1);
  CHECK(ev["events"][0]["track"] == n - 1);
  server.stop();
}
