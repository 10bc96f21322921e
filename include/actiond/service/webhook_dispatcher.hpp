#pragma once
// Delivers events to the configured webhook endpoints from the service's loop thread: one
// attempt in flight per endpoint, in event order, JSON POST over HTTP or HTTPS (certificates
// verified by default), Standard Webhooks headers, exponential backoff with a cap, and the
// queue kept in the event store so that a restart resumes it (at-least-once, same webhook-id).
// A slow or dead receiver only delays its own queue. 429 and 503 with Retry-After wait as asked (up
// to webhook_retry_after_max_s); 410 Gone disables the endpoint until the next start (its queue
// stays in the store, new events are not queued for it; /health and a metric say so).
#include "actiond/service/event_store.hpp"
#include "actiond/service/http_api.hpp"
#include "actiond/service/params.hpp"

#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

struct event;
struct event_base;
struct evdns_base;
struct evhttp_connection;
struct evhttp_request;

namespace actiond::service {

struct WebhookCounters {
  std::atomic<uint64_t> delivered{0}, attempt_failures{0}, failures{0}, queued{0};
  std::atomic<uint64_t> skipped_disabled{0};  // deliveries not queued because their endpoint is disabled
};
// Retry-After (RFC 9110 10.2.3): seconds, or an HTTP-date; nullopt when neither.
std::optional<double> parse_retry_after(const std::string& value, double now);

// The parts of an http(s) URL a delivery needs; throws InputError naming the URL otherwise.
struct WebhookUrl {
  bool https = false;
  std::string host;  // without brackets for IPv6
  int port = 0;
  std::string target;  // path and query, at least "/"
};
WebhookUrl parse_webhook_url(const std::string& url);
// Whether an event passes an endpoint's filters.
bool webhook_accepts(const WebhookParams& w, const Event& e);
// The delivered body: {"type", "timestamp" (ISO 8601 UTC), "data": event}.
std::string webhook_body(const Event& e, const std::string& name = "");

class WebhookDispatcher {
 public:
  // Validates every endpoint (URL, secret, CA file): throws InputError naming it.
  WebhookDispatcher(event_base* base, const ServiceParams& params, EventStore& store, WebhookCounters& counters);
  ~WebhookDispatcher();  // abandons attempts in flight (they stay queued in the store)
  WebhookDispatcher(const WebhookDispatcher&) = delete;
  WebhookDispatcher& operator=(const WebhookDispatcher&) = delete;

  // Loads the queue left in the store (dropping endpoints no longer configured).
  void load_pending();
  // The deliveries these events need (to be committed in the same transaction as them).
  std::vector<WebhookDelivery> select(const std::vector<Event>& events, double now) const;
  // Queues deliveries already committed to the store, then starts what is due.
  void enqueue(const std::vector<WebhookDelivery>& deliveries, double now);
  // Starts the attempts that are due (called on every tick).
  void poll(double now);
  // Nothing in flight and nothing due before `now`.
  bool idle(double now) const;
  size_t queued() const;
  // Every endpoint's state for /health (ok, retrying, disabled).
  std::vector<WebhookHealth> health() const;
  // Validates every endpoint as the constructor does (URL, secret, events, unique names, the CA
  // file readable), without creating anything: throws InputError naming the endpoint.
  static void check(const ServiceParams& params);

 private:
  struct Endpoint;
  static void on_done(evhttp_request* req, void* arg);
  void start_attempt(Endpoint& ep, double now);
  void finish_attempt(Endpoint& ep, int status, const std::string& error, double retry_after_s = 0);

  event_base* base_;
  evdns_base* dns_ = nullptr;
  const ServiceParams& params_;
  EventStore& store_;
  WebhookCounters& counters_;
  std::vector<std::unique_ptr<Endpoint>> endpoints_;
  std::vector<evhttp_connection*> finished_;  // freed on the next poll, outside their callbacks
  event* kick_ = nullptr;   // runs poll() right after an attempt ends
  event* timer_ = nullptr;  // runs poll() when the next retry is due
  bool shutting_down_ = false;
};

}  // namespace actiond::service
