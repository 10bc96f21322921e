#pragma once
// A real Server on an ephemeral loopback port with its store in a scratch folder.
#include "actiond/service/server.hpp"
#include "net_client.hpp"
#include "test_support.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <thread>

namespace actiond::test {

// The webhook signing secret of the webhook tests (Standard Webhooks' example format).
inline const std::string kWebhookSecret = "whsec_MfKQ9r8GKYqrTwjUPD8ILPZIo2LaLaSw";

inline service::ServiceParams loopback_params(const std::string& scratch) {
  service::ServiceParams p;
  p.listen = "127.0.0.1:0";
  p.store_path = (scratch_dir(scratch) / "events.db").string();
  p.ws_ping_interval_s = 0;
  p.webhook_backoff_initial_s = 0.05;
  p.webhook_backoff_max_s = 0.2;
  return p;
}

inline service::Event sample_event(service::EventType type, uint64_t track, const std::string& action,
                                   double confidence = 0.9, double start = 1700000000.0) {
  service::Event e;
  e.type = type;
  e.track = track;
  e.action = action;
  e.confidence = confidence;
  e.start_time = start;
  if (type == service::EventType::action_ended || type == service::EventType::track_lost) e.end_time = start + 3.0;
  e.position = {1.0f, 2.0f, 0.5f};
  return e;
}

// Waits (bounded) until `pred` holds.
template <class Pred>
bool eventually(Pred pred, int timeout_ms = 3000) {
  auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return pred();
}

inline nlohmann::json json_of(const HttpReply& r) {
  return nlohmann::json::parse(r.body, nullptr, false);
}

}  // namespace actiond::test
