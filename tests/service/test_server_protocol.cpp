// Protocol details (issue #24 row 12): Host is required for HTTP/1.1, a text frame must be UTF-8,
// authentication comes before query validation, tokens never reach the log, /metrics is the
// Prometheus route with histograms and build info (issue #21).
#include "actiond/service/redact.hpp"
#include "actiond/service/websocket_frame.hpp"
#include "server_fixture.hpp"

#include <sys/stat.h>

#include <fstream>

using namespace actiond;
using namespace actiond::service;
using actiond::test::http_get;
using actiond::test::raw_request;

TEST_CASE("protocol: HTTP/1.1 without Host is a 400; HTTP/1.0 without it is served; two Hosts are a 400") {
  auto p = test::loopback_params("proto_host");
  Server server(p);
  server.start();
  auto r = raw_request(server.port(), "GET /api/v1/tracks HTTP/1.1\r\nConnection: close\r\n\r\n");
  CHECK(r.status == 400);
  CHECK(test::json_of(r)["error"] == "bad_request");
  CHECK(raw_request(server.port(), "GET /api/v1/tracks HTTP/1.0\r\n\r\n").status == 200);
  CHECK(raw_request(server.port(), "GET /api/v1/tracks HTTP/1.1\r\nHost: a\r\nHost: b\r\nConnection: close\r\n\r\n").status ==
        400);
  CHECK(http_get(server.port(), "/api/v1/tracks").status == 200);
}

TEST_CASE("protocol: a text frame that is not UTF-8 closes the stream with 1007") {
  CHECK(valid_utf8("plain ascii"));
  CHECK(valid_utf8("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80"));
  CHECK_FALSE(valid_utf8("\xc3"));              // truncated
  CHECK_FALSE(valid_utf8("\xc0\xaf"));          // overlong
  CHECK_FALSE(valid_utf8("\xed\xa0\x80"));      // a surrogate
  CHECK_FALSE(valid_utf8("\xf4\x90\x80\x80"));  // above U+10FFFF
  CHECK_FALSE(valid_utf8("\xff"));
  auto p = test::loopback_params("proto_utf8");
  Server server(p);
  server.start();
  test::WsClient ws(server.port());
  REQUIRE(ws.handshake.status == 101);
  ws.send_frame(0x81, "ok \xc3\xa9");  // valid: ignored
  ws.send_frame(0x81, "bad \xc3\x28");
  std::optional<uint16_t> code;
  for (int i = 0; i < 10 && !code; ++i) {
    auto f = ws.read_frame(3000);
    if (!f) break;
    if (f->opcode == 0x8 && f->payload.size() >= 2) code = uint16_t((uint8_t(f->payload[0]) << 8) | uint8_t(f->payload[1]));
  }
  CHECK(code == std::optional<uint16_t>(ws_invalid_payload));
}

TEST_CASE("protocol: without the token, a bad query is a 401, not a 400 that names the parameters") {
  auto p = test::loopback_params("proto_auth_first");
  const auto token_path = test::scratch_dir("proto_auth_first_token") / "token";
  {
    std::ofstream(token_path) << "s3cret-token-value\n";
  }
  ::chmod(token_path.c_str(), 0600);
  p.token_file = token_path.string();
  Server server(p);
  server.start();
  CHECK(http_get(server.port(), "/api/v1/events?bogus=1").status == 401);
  CHECK(http_get(server.port(), "/api/v1/events?limit=1&limit=2").status == 401);
  CHECK(http_get(server.port(), "/api/v1/events?bogus=1", "Authorization: Bearer s3cret-token-value\r\n").status == 400);
  CHECK(http_get(server.port(), "/api/v1/stream?access_token=s3cret-token-value&bogus=1").status == 400);
}

TEST_CASE("protocol: a request target's token is redacted before it is logged") {
  CHECK(redact_uri("/api/v1/stream?access_token=abc123&action=walking") ==
        "/api/v1/stream?access_token=<redacted>&action=walking");
  CHECK(redact_uri("/api/v1/stream?action=x&ACCESS_TOKEN=abc") == "/api/v1/stream?action=x&ACCESS_TOKEN=<redacted>");
  CHECK(redact_uri("/api/v1/events?since=1") == "/api/v1/events?since=1");
  CHECK(redact_uri("/x?token=a&secret=b&password=c") == "/x?token=<redacted>&secret=<redacted>&password=<redacted>");
}

TEST_CASE("metrics: /metrics is the Prometheus route (alias /api/v1/metrics), with histograms and build info") {
  auto p = test::loopback_params("proto_metrics");
  Server server(p);
  server.start();
  StatusSnapshot st;
  st.camera_state = "connected";
  st.camera_ok = true;
  StatusSnapshot::Histogram h;
  h.bounds = {0.01, 0.1};
  h.counts = {3, 1, 1};
  h.sum = 0.5;
  h.count = 5;
  st.stage_histograms = {{"perception", h}};
  st.floor_found = true;
  st.camera_height_m = 2.25;
  st.camera_tilt_deg = 30;
  server.update_status(st);
  auto m = http_get(server.port(), "/metrics");
  REQUIRE(m.status == 200);
  CHECK(m.headers["content-type"].find("text/plain") == 0);
  CHECK(http_get(server.port(), "/api/v1/metrics").body.find("actiond_up 1") != std::string::npos);
  CHECK(m.body.find("# TYPE actiond_stage_latency_seconds histogram") != std::string::npos);
  CHECK(m.body.find("actiond_stage_latency_seconds_bucket{stage=\"perception\",le=\"0.01\"} 3\n") != std::string::npos);
  CHECK(m.body.find("actiond_stage_latency_seconds_bucket{stage=\"perception\",le=\"0.1\"} 4\n") != std::string::npos);
  CHECK(m.body.find("actiond_stage_latency_seconds_bucket{stage=\"perception\",le=\"+Inf\"} 5\n") != std::string::npos);
  CHECK(m.body.find("actiond_stage_latency_seconds_sum{stage=\"perception\"} 0.5\n") != std::string::npos);
  CHECK(m.body.find("actiond_stage_latency_seconds_count{stage=\"perception\"} 5\n") != std::string::npos);
  CHECK(m.body.find("actiond_build_info{version=\"") != std::string::npos);
  auto health = test::json_of(http_get(server.port(), "/api/v1/health"));
  CHECK(health["floor"]["camera_height_m"].get<double>() == doctest::Approx(2.25));
  CHECK(health["floor"]["tilt_deg"].get<double>() == doctest::Approx(30));
}
