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
