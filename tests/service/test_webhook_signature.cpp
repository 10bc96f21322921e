#include "actiond/core/error.hpp"
#include "actiond/service/webhook_dispatcher.hpp"
#include "actiond/service/webhook_signature.hpp"
#include "test_support.hpp"

#include <nlohmann/json.hpp>

using namespace actiond;
using namespace actiond::service;

TEST_CASE("signatures match the Standard Webhooks reference vector") {
  // The example of the Standard Webhooks specification (checked with Python's hmac module).
  const std::string secret = "whsec_MfKQ9r8GKYqrTwjUPD8ILPZIo2LaLaSw";
  const std::string id = "msg_p5jXN8AQM9LWM0D4loKWxJek", body = R"({"test": 2432232314})";
  CHECK(sign_webhook(secret, id, 1614265330, body) == "v1,g0hM9SsE+OTPJTGt/tmIKtSyZlE3uFJELVlNIOLJ1OE=");
  CHECK(verify_webhook(secret, id, "1614265330", body, "v1,g0hM9SsE+OTPJTGt/tmIKtSyZlE3uFJELVlNIOLJ1OE=", 1614265330));
  // Key rotation: any of several signatures may match.
  CHECK(verify_webhook(secret, id, "1614265330", body, "v1,AAAA v1,g0hM9SsE+OTPJTGt/tmIKtSyZlE3uFJELVlNIOLJ1OE=",
                       1614265330));
  CHECK_FALSE(verify_webhook(secret, id, "1614265330", body + " ", "v1,g0hM9SsE+OTPJTGt/tmIKtSyZlE3uFJELVlNIOLJ1OE=",
                             1614265330));
  // Outside the tolerance: a replay.
  CHECK_FALSE(verify_webhook(secret, id, "1614265330", body, "v1,g0hM9SsE+OTPJTGt/tmIKtSyZlE3uFJELVlNIOLJ1OE=",
                             1614265330 + 301));
  CHECK_FALSE(verify_webhook(secret, id, "16x", body, "v1,g0hM9SsE+OTPJTGt/tmIKtSyZlE3uFJELVlNIOLJ1OE=", 1614265330));
}

TEST_CASE("secrets: generated ones verify, malformed ones are refused with a message") {
  std::string s = generate_webhook_secret();
  CHECK(s.rfind("whsec_", 0) == 0);
  CHECK(webhook_secret_key(s).size() == 32);
  CHECK(verify_webhook(s, "evt_1", "100", "{}", sign_webhook(s, "evt_1", 100, "{}"), 100));
  CHECK_THROWS_WITH_AS(webhook_secret_key("whsec_not base64!"), doctest::Contains("base64"), InputError);
}

TEST_CASE("webhook URLs and filters") {
  auto u = parse_webhook_url("https://alerts.example.com/hook?x=1");
  CHECK(u.https);
  CHECK(u.host == "alerts.example.com");
  CHECK(u.port == 443);
  CHECK(u.target == "/hook?x=1");
  auto v = parse_webhook_url("http://127.0.0.1:9000");
  CHECK(v.port == 9000);
  CHECK(v.target == "/");
  CHECK_THROWS_AS(parse_webhook_url("ftp://x/"), InputError);
  CHECK_THROWS_AS(parse_webhook_url("not a url"), InputError);

  WebhookParams w;
  w.actions = {"falling"};
  w.min_confidence = 0.5;
  Event e;
  e.type = EventType::action_started;
  e.action = "falling";
  e.confidence = 0.7;
  CHECK(webhook_accepts(w, e));
  e.confidence = 0.4;
  CHECK_FALSE(webhook_accepts(w, e));
  e.confidence = 0.7;
  e.action = "walking";
  CHECK_FALSE(webhook_accepts(w, e));
  e.action = "falling";
  e.type = EventType::track_new;  // not in the default event types
  CHECK_FALSE(webhook_accepts(w, e));
  w.min_duration_s = 2.0;
  e.type = EventType::action_ended;
  e.start_time = 100, e.end_time = 101.5;
  CHECK_FALSE(webhook_accepts(w, e));
  e.end_time = 102.5;
  CHECK(webhook_accepts(w, e));
  e.type = EventType::action_started, e.end_time.reset();
  CHECK_FALSE(webhook_accepts(w, e));  // no duration known yet

  auto body = nlohmann::json::parse(webhook_body(e));
  CHECK(body["type"] == "action_started");
  CHECK(body["timestamp"] == "1970-01-01T00:01:40.000Z");
  CHECK(body["data"]["action"] == "falling");
}
