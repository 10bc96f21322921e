// Webhook deliveries to a loopback receiver in the test: filters, Standard Webhooks signatures,
// retries, a receiver that comes back, permanent failures, and the queue surviving kill -9.
#include "actiond/core/clock.hpp"
#include "actiond/service/event_store.hpp"
#include "actiond/service/webhook_signature.hpp"
#include "server_fixture.hpp"

#include <netinet/in.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <set>

using namespace actiond;
using namespace actiond::service;
using actiond::test::eventually;
using actiond::test::WebhookReceiver;

namespace {

WebhookParams hook(int port, const std::string& name) {
  WebhookParams w;
  w.name = name;
  w.url = "http://127.0.0.1:" + std::to_string(port) + "/hooks/actiond?k=1";
  w.secret = test::kWebhookSecret;
  return w;
}

// A port nobody listens on (bound, read, released).
int free_port() {
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}
}  // namespace

TEST_CASE("webhooks: filtered, signed deliveries that verify") {
  WebhookReceiver rx;
  auto p = test::loopback_params("wh_deliver");
  auto w = hook(rx.port(), "alerts");
  w.actions = {"falling"};
  w.min_confidence = 0.5;
  p.webhooks = {w};
  Server server(p);
  server.start();
  server.publish(test::sample_event(EventType::action_started, 1, "walking", 0.9));  // wrong action
  server.publish(test::sample_event(EventType::action_started, 1, "falling", 0.3));  // too unsure
  server.publish(test::sample_event(EventType::track_new, 1, "falling", 0.9));       // not a sent type
  const uint64_t a = server.publish(test::sample_event(EventType::action_started, 2, "falling", 0.8));
  const uint64_t b = server.publish(test::sample_event(EventType::action_ended, 2, "falling", 0.8));
  REQUIRE(rx.wait_for(2, 5000));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  auto reqs = rx.requests();
  REQUIRE(reqs.size() == 2);  // nothing else got through the filters
  const uint64_t expected[2] = {a, b};
  for (size_t i = 0; i < 2; ++i) {
    const auto& r = reqs[i];
    CHECK(r.target == "/hooks/actiond?k=1");
    CHECK(r.headers.at("content-type") == "application/json");
    CHECK(r.headers.at("webhook-id") == "evt_" + std::to_string(expected[i]));
    const std::string ts = r.headers.at("webhook-timestamp");
    CHECK(std::abs(std::stoll(ts) - int64_t(wall_seconds())) < 10);
    CHECK(verify_webhook(test::kWebhookSecret, r.headers.at("webhook-id"), ts, r.body, r.headers.at("webhook-signature"),
                         int64_t(wall_seconds())));
    CHECK_FALSE(verify_webhook("whsec_" + std::string("AAAAAAAAAAAAAAAAAAAAAAAA"), r.headers.at("webhook-id"),
                               ts, r.body, r.headers.at("webhook-signature"), int64_t(wall_seconds())));
    auto j = nlohmann::json::parse(r.body);
    CHECK(j["data"]["id"] == expected[i]);
    CHECK(j["data"]["action"] == "falling");
  }
  CHECK(nlohmann::json::parse(reqs[1].body)["type"] == "action_ended");
  CHECK(eventually(
      [&] { return server.counters().webhook_deliveries == 2 && server.counters().webhook_queued == 0; }));
}

TEST_CASE("webhooks: failed attempts are retried with the same webhook-id; permanent failures are counted") {
  // The receiver fails the first two attempts.
  WebhookReceiver rx([](size_t i) { return i < 2 ? 503 : 200; });
  auto p = test::loopback_params("wh_retry");
  p.webhooks = {hook(rx.port(), "flaky")};
  {
    Server server(p);
    server.start();
    const uint64_t id = server.publish(test::sample_event(EventType::action_started, 3, "pointing"));
    REQUIRE(rx.wait_for(3, 5000));
    auto reqs = rx.requests();
    for (auto& r : reqs) CHECK(r.headers.at("webhook-id") == "evt_" + std::to_string(id));
    CHECK(eventually([&] { return server.counters().webhook_deliveries == 1; }));
    CHECK(server.counters().webhook_attempt_failures == 2);
    CHECK(server.counters().webhook_failures == 0);
  }
  // A receiver that always fails: given up after max_attempts, counted, queue empty.
  WebhookReceiver down([](size_t) { return 500; });
  auto q = test::loopback_params("wh_permanent");
  q.webhooks = {hook(down.port(), "broken")};
  q.webhook_max_attempts = 3;
  Server server(q);
  server.start();
  server.publish(test::sample_event(EventType::action_started, 3, "pointing"));
  REQUIRE(eventually([&] { return server.counters().webhook_failures == 1; }, 5000));
  CHECK(down.count() == 3);
  CHECK(server.counters().webhook_queued == 0);
  auto m = test::http_get(server.port(), "/api/v1/metrics");
  CHECK(m.body.find("actiond_webhook_failures_total 1\n") != std::string::npos);
  CHECK(m.body.find("actiond_webhook_attempt_failures_total 3\n") != std::string::npos);
}

TEST_CASE("webhooks: deliveries wait for a receiver that is down and arrive when it comes back") {
  const int port = free_port();
  auto p = test::loopback_params("wh_comeback");
  p.webhooks = {hook(port, "late")};
  Server server(p);
  server.start();
  std::vector<uint64_t> ids;
  for (int i = 0; i < 5; ++i)
    ids.push_back(server.publish(test::sample_event(EventType::action_started, 1, "waving")));
  REQUIRE(eventually([&] { return server.counters().webhook_attempt_failures >= 2; }, 5000));
  CHECK(server.counters().webhook_deliveries == 0);
  // Meanwhile the stream and the API are not held up by the dead receiver.
  CHECK(test::http_get(server.port(), "/api/v1/health").status == 503);
  WebhookReceiver rx([](size_t) { return 200; }, port);
  REQUIRE(rx.wait_for(5, 5000));
  auto reqs = rx.requests();
  for (size_t i = 0; i < 5; ++i)
    CHECK(reqs[i].headers.at("webhook-id") == "evt_" + std::to_string(ids[i]));  // in order
  CHECK(eventually([&] { return server.counters().webhook_queued == 0; }));
}

TEST_CASE("webhooks: a receiver that hangs does not delay the stream") {
  std::atomic<bool> release{false};
  WebhookReceiver rx([&](size_t) {
    for (int i = 0; i < 300 && !release; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return 200;
  });
  auto p = test::loopback_params("wh_hang");
  p.webhooks = {hook(rx.port(), "slow")};
  Server server(p);
  server.start();
  test::WsClient ws(server.port());
  REQUIRE(ws.handshake.status == 101);
  REQUIRE(eventually([&] { return server.counters().ws_clients == 1; }));
  server.publish(test::sample_event(EventType::action_started, 1, "walking"));
  REQUIRE(rx.wait_for(1, 3000));  // the receiver now holds the first delivery
  for (int i = 0; i < 20; ++i) server.publish(test::sample_event(EventType::action_started, 2, "walking"));
  int got = 0;
  while (got < 21 && ws.read_text(1500)) ++got;
  CHECK(got == 21);  // all arrived while the receiver still holds the first delivery
  CHECK(rx.count() == 1);
  release = true;
  CHECK(rx.wait_for(21, 5000));
}

// The events carry the current time: the restart applies retention (30 days by default), which
// once deleted the test's 2023-dated events, and with them every delivery still to be retried.
TEST_CASE("kill -9: every event a client saw is in the store, and undelivered webhooks are retried") {
  const int hook_port = free_port();  // nobody listens while the first process runs
  auto p = test::loopback_params("wh_kill9");
  p.webhooks = {hook(hook_port, "durable")};
  p.webhook_max_attempts = 1000;  // still queued when killed
  int pipefd[2];
  REQUIRE(::pipe(pipefd) == 0);
  pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    ::close(pipefd[0]);
    try {
      Server server(p);
      server.start();
      int port = server.port();
      if (::write(pipefd[1], &port, sizeof port) != sizeof port) ::_exit(1);
      for (int i = 0; i < 400; ++i) {
        server.publish(
            test::sample_event(EventType::action_started, uint64_t(i), "walking", 0.9, wall_seconds()));
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
      std::this_thread::sleep_for(std::chrono::seconds(30));  // killed long before
    } catch (...) {
    }
    ::_exit(0);
  }
  ::close(pipefd[1]);
  int port = 0;
  REQUIRE(::read(pipefd[0], &port, sizeof port) == sizeof port);
  ::close(pipefd[0]);
  std::set<uint64_t> seen;
  {
    test::WsClient ws(port);
    REQUIRE(ws.handshake.status == 101);
    while (seen.size() < 100) {
      auto m = ws.read_text(3000);
      if (!m) break;
      seen.insert(nlohmann::json::parse(*m)["id"].get<uint64_t>());
    }
    ::kill(child, SIGKILL);  // while it is still publishing
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  CHECK(WIFSIGNALED(status));
  REQUIRE(seen.size() == 100);
  std::vector<uint64_t> committed;
  {
    EventStore store(p.store_path);
    for (uint64_t id : seen) CHECK(store.get(id).has_value());  // published only once committed
    EventQuery all;
    all.limit = 100000;
    all.newest_first = false;
    for (auto& e : store.query(all)) committed.push_back(e.id);
    CHECK(store.pending_deliveries().size() == committed.size());  // none could be delivered
  }
  // Restart on the same store with the receiver up: every committed event is delivered.
  WebhookReceiver rx([](size_t) { return 200; }, hook_port);
  Server server(p);
  server.start();
  REQUIRE(rx.wait_for(committed.size(), 15000));
  std::set<std::string> ids;
  for (auto& r : rx.requests()) ids.insert(r.headers.at("webhook-id"));
  for (uint64_t id : committed) CHECK(ids.count("evt_" + std::to_string(id)) == 1);
  // New ids continue above the old ones.
  CHECK(server.publish(test::sample_event(EventType::track_new, 1, "")) > committed.back());
}

// Issue #24 row 7: 410 disables that endpoint only, keeps what was queued for it and says so.
TEST_CASE("webhooks: 410 Gone disables that endpoint (health, metric), the others get every event") {
  WebhookReceiver gone([](size_t) { return 410; });
  WebhookReceiver ok([](size_t) { return 200; });
  auto p = test::loopback_params("wh_410");
  p.webhooks = {hook(gone.port(), "gone"), hook(ok.port(), "ok")};
  Server server(p);
  server.start();
  for (int i = 0; i < 20; ++i) server.publish(test::sample_event(EventType::action_started, uint64_t(i), "walking"));
  REQUIRE(ok.wait_for(20, 5000));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  CHECK(gone.count() == 1);  // disabled after its first answer: no attempt per event
  auto h = test::http_get(server.port(), "/api/v1/health");
  CHECK(h.status == 503);
  auto j = test::json_of(h);
  bool found = false;
  for (auto& w : j["webhooks"])
    if (w["name"] == "gone") {
      found = true;
      CHECK(w["state"] == "disabled");
    }
  CHECK(found);
  CHECK(test::http_get(server.port(), "/metrics").body.find("actiond_webhook_endpoints_disabled 1\n") !=
        std::string::npos);
  CHECK(server.counters().webhook_failures == 0);  // nothing given up: kept for the next start
  for (int i = 20; i < 25; ++i) server.publish(test::sample_event(EventType::action_started, uint64_t(i), "walking"));
  REQUIRE(ok.wait_for(25, 5000));
  server.stop();
  EventStore store(p.store_path);
  size_t kept = 0;
  for (auto& d : store.pending_deliveries()) kept += d.endpoint == "gone";
  CHECK(kept >= 1);  // the ones queued before it was disabled stay; later ones were not queued for it
  CHECK(kept <= 20);
}

TEST_CASE("webhooks: 429 and 503 honour Retry-After") {
  WebhookReceiver rx([](size_t i) { return i == 0 ? 429 : i == 1 ? 503 : 200; }, 0,
                     [](size_t i) { return i < 2 ? std::string("Retry-After: 1\r\n") : std::string(); });
  auto p = test::loopback_params("wh_retry_after");
  p.webhooks = {hook(rx.port(), "ra")};
  Server server(p);
  server.start();
  server.publish(test::sample_event(EventType::action_started, 1, "walking"));
  REQUIRE(rx.wait_for(3, 8000));
  auto r = rx.requests();
  // The backoff of these tests is 0.05 s; the receiver asked for 1 s each time.
  CHECK(r[1].when - r[0].when >= std::chrono::milliseconds(900));
  CHECK(r[2].when - r[1].when >= std::chrono::milliseconds(900));
}

TEST_CASE("webhooks: the default schedule keeps retrying for at least a day") {
  ServiceParams d;
  double t = 0;
  int attempts = 1;
  for (double delay = d.webhook_backoff_initial_s; attempts < d.webhook_max_attempts; ++attempts) {
    t += delay;
    delay = std::min(d.webhook_backoff_max_s, delay * 2);
  }
  MESSAGE("the default schedule gives up after " << t / 3600 << " hours");
  CHECK(t >= 86400.0);
}
