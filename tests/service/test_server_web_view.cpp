// The web view's routes on a real Server: the compiled-in page and OpenAPI document (no token),
// the newest frame as a PNG, the model, event snapshots, and the WebSocket's subprotocol auth.
#include "actiond/service/server.hpp"
#include "actiond/service/web_view.hpp"
#include "server_fixture.hpp"

#include <sys/stat.h>

#include <fstream>
#include <sstream>

using namespace actiond;
using namespace actiond::service;
using test::http_get;
using test::json_of;

namespace {
std::string read_source_file(const std::string& rel) {
  std::ifstream f(test::source_dir() / rel);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

FramePicture small_frame(uint64_t index) {
  FramePicture f;
  f.frame = index;
  f.width = 32, f.height = 24;
  f.depth.assign(32 * 24, 1500);
  f.boxes = {{3, 4, 4, 12, 20}};
  return f;
}

const std::string kAuth = "Authorization: Bearer web-view-token\r\n";
}  // namespace

TEST_CASE("web view: the page and the OpenAPI document are compiled in and served without a token") {
  auto dir = test::scratch_dir("web_view_token");
  const std::string token_path = (dir / "token").string();
  std::ofstream(token_path) << "web-view-token\n";
  ::chmod(token_path.c_str(), 0600);
  auto p = test::loopback_params("web_view");
  p.token_file = token_path;
  Server server(p);
  server.set_model({"/models/x.model", {"standing", "walking"}});
  server.start();
  const int port = server.port();

  auto page = http_get(port, "/");
  CHECK(page.status == 200);
  CHECK(page.headers["content-type"] == "text/html; charset=utf-8");
  CHECK(page.body == read_source_file("web/index.html"));
  CHECK(http_get(port, "/app.js").body == read_source_file("web/app.js"));
  CHECK(http_get(port, "/style.css").headers["content-type"] == "text/css; charset=utf-8");
  auto doc = http_get(port, "/api/v1/openapi.json");
  CHECK(doc.status == 200);
  CHECK(doc.body == read_source_file("docs/openapi.json"));
  CHECK(http_get(port, "/index.html").status == 404);

  // The data needs the token.
  CHECK(http_get(port, "/api/v1/frame.png").status == 401);
  CHECK(http_get(port, "/api/v1/model").status == 401);
  auto model = json_of(http_get(port, "/api/v1/model", kAuth));
  CHECK(model["model"] == "/models/x.model");
  CHECK(model["classes"] == nlohmann::json({"standing", "walking"}));

  // The frame: 503 until the pipeline offers one, then a PNG naming its frame.
  auto none = http_get(port, "/api/v1/frame.png", kAuth);
  CHECK(none.status == 503);
  CHECK(json_of(none)["error"] == "no_frame");
  server.update_frame(small_frame(41));
  auto png = http_get(port, "/api/v1/frame.png", kAuth);
  CHECK(png.status == 200);
  CHECK(png.headers["content-type"] == "image/png");
  CHECK(png.headers["x-actiond-frame"] == "41");
  CHECK(png.body.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0);
  CHECK(png.body == encode_png(render_picture(small_frame(41), {})));

  // The stream takes the token as the subprotocol bearer.TOKEN and answers actiond.v1.
  {
    test::WsClient ws(port, "/api/v1/stream", "Sec-WebSocket-Protocol: actiond.v1, bearer.web-view-token\r\n");
    CHECK(ws.handshake.status == 101);
    CHECK(ws.handshake.headers["sec-websocket-protocol"] == "actiond.v1");
  }
  {
    test::WsClient ws(port, "/api/v1/stream", "Sec-WebSocket-Protocol: actiond.v1, bearer.wrong\r\n");
    CHECK(ws.handshake.status == 401);
  }
  {
    // The page's own origin needs no cors_origins entry; another origin is still refused.
    test::WsClient ws(port, "/api/v1/stream", kAuth + "Origin: http://127.0.0.1\r\n");
    CHECK(ws.handshake.status == 101);
    test::WsClient evil(port, "/api/v1/stream", kAuth + "Origin: http://evil.example\r\n");
    CHECK(evil.handshake.status == 403);
  }
}

TEST_CASE("web view: an event's snapshot is stored with it, linked from the event and served as a PNG") {
  auto p = test::loopback_params("web_view_snapshot");
  Server server(p);
  server.start();
  const int port = server.port();
  test::WsClient ws(port);
  REQUIRE(ws.handshake.status == 101);
  Event started = test::sample_event(EventType::action_started, 3, "pointing");
  started.snapshot_png = encode_png(render_picture(small_frame(7), {}));
  const uint64_t a = server.publish(started);
  const uint64_t b = server.publish(test::sample_event(EventType::track_new, 4, ""));
  REQUIRE(test::eventually([&] { return server.counters().events_committed == 2; }));
  auto first = ws.read_frame();
  REQUIRE(first.has_value());
  CHECK(nlohmann::json::parse(first->payload)["snapshot"] == "/api/v1/events/" + std::to_string(a) + "/snapshot.png");
  auto events = json_of(http_get(port, "/api/v1/events?order=asc"))["events"];
  REQUIRE(events.size() == 2);
  CHECK(events[0]["snapshot"] == "/api/v1/events/" + std::to_string(a) + "/snapshot.png");
  CHECK(events[1]["snapshot"].is_null());
  auto snap = http_get(port, "/api/v1/events/" + std::to_string(a) + "/snapshot.png");
  CHECK(snap.status == 200);
  CHECK(snap.headers["content-type"] == "image/png");
  CHECK(snap.body == started.snapshot_png);
  auto without = http_get(port, "/api/v1/events/" + std::to_string(b) + "/snapshot.png");
  CHECK(without.status == 404);
  CHECK(json_of(without)["message"].get<std::string>().find("has no snapshot") != std::string::npos);
  CHECK(http_get(port, "/api/v1/events/999/snapshot.png").status == 404);
  CHECK(http_get(port, "/api/v1/events/x1/snapshot.png").status == 404);
}

TEST_CASE("web view: helpers parse the snapshot route and the subprotocol list") {
  CHECK(snapshot_route("/api/v1/events/12/snapshot.png") == std::optional<uint64_t>(12));
  CHECK_FALSE(snapshot_route("/api/v1/events//snapshot.png"));
  CHECK_FALSE(snapshot_route("/api/v1/events/1a/snapshot.png"));
  CHECK_FALSE(snapshot_route("/api/v1/events/12"));
  CHECK_FALSE(snapshot_route("/api/v1/events/99999999999999999999/snapshot.png"));
  CHECK(subprotocol_token("actiond.v1, bearer.abc") == "abc");
  CHECK(subprotocol_token("actiond.v1") == "");
  CHECK(offers_stream_protocol(" actiond.v1 ,bearer.x"));
  CHECK_FALSE(offers_stream_protocol("actiond.v2"));
  CHECK(keeps_snapshot(EventType::action_started));
  CHECK_FALSE(keeps_snapshot(EventType::action_ended));
  CHECK_FALSE(keeps_snapshot(EventType::track_new));
}
