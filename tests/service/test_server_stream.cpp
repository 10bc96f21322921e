// The WebSocket stream on a real server: handshake, frames, filter, slow clients, shutdown.
#include "actiond/service/event_store.hpp"
#include "server_fixture.hpp"

#include <unistd.h>

using namespace actiond;
using namespace actiond::service;
using actiond::test::eventually;
using actiond::test::WsClient;

namespace {
uint16_t close_code(const WsClient::Frame& f) {
  return f.payload.size() >= 2 ? uint16_t((uint8_t(f.payload[0]) << 8) | uint8_t(f.payload[1])) : 0;
}
std::optional<WsClient::Frame> next_non_ping(WsClient& ws, int timeout_ms = 3000) {
  for (;;) {
    auto f = ws.read_frame(timeout_ms);
    if (!f || f->opcode != 0x9) return f;
  }
}
}  // namespace

TEST_CASE("stream: handshake, event messages, filter by action") {
  auto p = test::loopback_params("ws_basic");
  Server server(p);
  server.start();
  const int port = server.port();
  WsClient all(port);
  REQUIRE(all.handshake.status == 101);
  CHECK(all.handshake.headers["sec-websocket-accept"] == "s3pPLMBiTxaQ9kYGzzhZRbK+xOo=");
  CHECK(all.handshake.headers["upgrade"] == "websocket");
  WsClient pointing(port, "/api/v1/stream?action=pointing,waving");
  REQUIRE(pointing.handshake.status == 101);
  WsClient ended(port, "/api/v1/stream?type=action_ended");
  REQUIRE(ended.handshake.status == 101);
  REQUIRE(eventually([&] { return server.counters().ws_clients == 3; }));

  auto e1 = test::sample_event(EventType::action_started, 7, "walking", 0.81, 1700000000.25);
  auto e2 = test::sample_event(EventType::action_ended, 7, "pointing", 0.92, 1700000001.0);
  const uint64_t id1 = server.publish(e1), id2 = server.publish(e2);

  auto m1 = all.read_text();
  REQUIRE(m1);
  auto j1 = nlohmann::json::parse(*m1);
  CHECK(j1["type"] == "action_started");
  CHECK(j1["id"] == id1);
  CHECK(j1["track"] == 7);
  CHECK(j1["action"] == "walking");
  CHECK(j1["confidence"].get<double>() == doctest::Approx(0.81));
  CHECK(j1["start_time"].get<double>() == doctest::Approx(1700000000.25));
  CHECK(j1["end_time"].is_null());
  CHECK(j1["position"] == nlohmann::json({1.0, 2.0, 0.5}));
  auto m2 = all.read_text();
  REQUIRE(m2);
  CHECK(nlohmann::json::parse(*m2)["end_time"].get<double>() == doctest::Approx(1700000004.0));

  auto only = pointing.read_text();  // the walking event was filtered out
  REQUIRE(only);
  CHECK(nlohmann::json::parse(*only)["id"] == id2);
  auto only_ended = ended.read_text();
  REQUIRE(only_ended);
  CHECK(nlohmann::json::parse(*only_ended)["id"] == id2);
  CHECK_FALSE(pointing.read_text(200).has_value());
}

TEST_CASE("stream: ping/pong, fragments, close, and protocol errors") {
  auto p = test::loopback_params("ws_frames");
  p.ws_max_message_bytes = 1000;
  Server server(p);
  server.start();
  const int port = server.port();
  {
    WsClient ws(port);
    REQUIRE(ws.handshake.status == 101);
    ws.send_frame(0x89, "are you there");
    auto pong = ws.read_frame();
    REQUIRE(pong);
    CHECK(pong->opcode == 0xA);
    CHECK(pong->payload == "are you there");
    // A fragmented message with a ping in between: accepted, the ping answered.
    ws.send_frame(0x01, "{\"hel");
    ws.send_frame(0x89, "mid");
    ws.send_frame(0x80, "lo\":1}");
    auto mid = ws.read_frame();
    REQUIRE(mid);
    CHECK(mid->opcode == 0xA);
    CHECK(mid->payload == "mid");
    // Still open: an event arrives.
    server.publish(test::sample_event(EventType::track_new, 1, ""));
    auto ev = ws.read_text();
    REQUIRE(ev);
    CHECK(nlohmann::json::parse(*ev)["type"] == "track_new");
    // A close is echoed with its code, then the server closes the socket.
    ws.send_frame(0x88, std::string("\x03\xe8", 2));
    auto c = next_non_ping(ws);
    REQUIRE(c);
    CHECK(c->opcode == 0x8);
    CHECK(close_code(*c) == 1000);
    CHECK(test::closed_by_peer(ws.fd(), 2000));
  }
  {
    WsClient ws(port);
    ws.send_frame(0x81, "unmasked", /*masked=*/false);
    auto c = next_non_ping(ws);
    REQUIRE(c);
    CHECK(c->opcode == 0x8);
    CHECK(close_code(*c) == 1002);
    CHECK(test::closed_by_peer(ws.fd(), 2000));
  }
  {
    WsClient ws(port);
    ws.send_frame(0x82, std::string(5000, 'x'));
    auto c = next_non_ping(ws);
    REQUIRE(c);
    CHECK(close_code(*c) == 1009);
  }
  {
    WsClient ws(port);
    test::send_all(ws.fd(), std::string("\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff", 14));
    auto c = next_non_ping(ws);
    REQUIRE(c);
    CHECK(close_code(*c) == 1002);
  }
  // Bad handshakes are plain HTTP errors.
  auto bad_key = test::raw_request(
      port,
      "GET /api/v1/stream HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
      "Sec-WebSocket-Key: short\r\nSec-WebSocket-Version: 13\r\nConnection: close\r\n\r\n");
  CHECK(bad_key.status == 400);
  auto old = test::raw_request(
      port,
      "GET /api/v1/stream HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 8\r\n\r\n");
  CHECK(old.status == 426);
  CHECK(old.headers["sec-websocket-version"] == "13");
  WsClient bad_filter(port, "/api/v1/stream?type=sneezed");
  CHECK(bad_filter.handshake.status == 400);
  CHECK(eventually([&] { return server.counters().ws_clients == 0; }));
}

// A steady publisher once starved the loop's sockets (libevent ran the re-activated wake-up in
// the same pass, so nothing was written and every client looked slow): this is the regression.
TEST_CASE("stream: a client that never reads is disconnected, the others keep receiving") {
  auto p = test::loopback_params("ws_slow");
  p.ws_send_buffer_bytes = 65536;
  Server server(p);
  server.start();
  const int port = server.port();
  WsClient stalled(port, "/api/v1/stream", "", /*rcvbuf=*/4096);  // never reads
  REQUIRE(stalled.handshake.status == 101);
  std::vector<std::unique_ptr<WsClient>> readers;
  for (int i = 0; i < 3; ++i) {
    readers.push_back(std::make_unique<WsClient>(port));
    REQUIRE(readers.back()->handshake.status == 101);
  }
  REQUIRE(eventually([&] { return server.counters().ws_clients == 4; }));
  const int n = 3000;  // ~600 kB of messages: far beyond what the stalled client's buffers hold
  std::vector<std::thread> threads;
  std::vector<int> received(readers.size(), 0);
  std::vector<uint64_t> last_id(readers.size(), 0);
  for (size_t r = 0; r < readers.size(); ++r) {
    threads.emplace_back([&, r] {
      while (received[r] < n) {
        auto m = readers[r]->read_text(5000);
        if (!m) break;
        last_id[r] = nlohmann::json::parse(*m)["id"].get<uint64_t>();
        ++received[r];
      }
    });
  }
  uint64_t last = 0;
  for (int i = 0; i < n; ++i) {
    last = server.publish(test::sample_event(EventType::action_started, uint64_t(i), "walking"));
    if (i % 10 == 9) std::this_thread::sleep_for(std::chrono::milliseconds(1));  // ~10 events per wake-up
  }
  for (auto& t : threads) t.join();
  for (size_t r = 0; r < readers.size(); ++r) {
    CHECK(received[r] == n);
    CHECK(last_id[r] == last);
  }
  // Closed with 1008 and gone once its close frame is out or 2 s later (it does not read).
  CHECK(eventually([&] { return server.counters().ws_slow_disconnects == 1; }, 4000));
  CHECK(eventually([&] { return server.counters().ws_clients == 3; }, 4000));
  CHECK(test::closed_by_peer(stalled.fd(), 4000));
  auto m = test::http_get(port, "/api/v1/metrics");
  CHECK(m.body.find("actiond_websocket_slow_disconnects_total 1\n") != std::string::npos);
}

TEST_CASE("stream: stop() closes clients with 1001 and commits what was published") {
  auto p = test::loopback_params("ws_stop");
  Server server(p);
  server.start();
  WsClient ws(server.port());
  REQUIRE(ws.handshake.status == 101);
  REQUIRE(eventually([&] { return server.counters().ws_clients == 1; }));
  for (int i = 0; i < 50; ++i) server.publish(test::sample_event(EventType::action_started, 1, "walking"));
  server.stop(std::chrono::milliseconds(2000));
  int texts = 0;
  std::optional<WsClient::Frame> f;
  while ((f = ws.read_frame(2000)) && f->opcode == 0x1) ++texts;
  REQUIRE(f);
  CHECK(f->opcode == 0x8);
  CHECK(close_code(*f) == 1001);
  CHECK(texts == 50);
  EventStore store(p.store_path);
  CHECK(store.count() == 50);
}
