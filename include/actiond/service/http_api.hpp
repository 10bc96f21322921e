#pragma once
// The REST API under /api/v1, as functions of a request and a snapshot of the service's state
// (ApiContext), so that routing, validation and the JSON shapes are one readable file. Errors
// are {"error": CODE, "message": TEXT} with the matching HTTP status. Loop thread only.
#include "actiond/service/event.hpp"
#include "actiond/service/event_store.hpp"
#include "actiond/service/params.hpp"
#include "actiond/service/request_guard.hpp"

#include <array>
#include <atomic>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

struct evhttp_request;

namespace actiond::service {

class LatestFrame;
struct ModelInfo;

struct MetricsSnapshot {
  uint64_t events_committed = 0, events_refused = 0, http_requests = 0, ws_clients = 0, ws_sent = 0, ws_slow = 0;
  uint64_t ws_ping_timeouts = 0, accept_errors = 0, header_timeouts = 0, http_paused_reads = 0;
  uint64_t store_failures = 0, events_waiting = 0, webhook_disabled = 0, webhook_skipped = 0;
  std::array<uint64_t, kEventTypeCount> events_by_type{};     // by EventType
  std::array<uint64_t, 6> responses_by_class{};  // [1] = 1xx ... [5] = 5xx
  uint64_t webhook_delivered = 0, webhook_attempt_failures = 0, webhook_failures = 0, webhook_queued = 0;
  uint64_t store_events = 0, retention_deleted = 0;
  int64_t store_bytes = 0;
};

// One webhook endpoint as /health reports it.
struct WebhookHealth {
  std::string name;
  std::string state = "ok";  // "ok", "retrying" (the last attempt failed) or "disabled" (410 Gone)
  size_t queued = 0;
  int last_status = 0;       // HTTP status of the last attempt (0 = none or no response)
  std::string last_error;
};

struct ApiContext {
  std::vector<TrackSnapshot> tracks;
  double tracks_time = 0;
  StatusSnapshot status;
  std::vector<std::pair<std::string, std::string>> config_values;  // already redacted
  const EventStore* store = nullptr;
  double uptime_s = 0;
  const ServiceParams* params = nullptr;
  const std::string* token = nullptr;  // "" = no auth
  MetricsSnapshot metrics;
  LatestFrame* frame = nullptr;        // GET /api/v1/frame.png (null: 503)
  const ModelInfo* model = nullptr;    // GET /api/v1/model (null: "none")
  double monotonic_s = 0;              // now, for the frame's rate limit
  double status_age_s = 0;            // since the app last updated `status` (its pipeline thread)
  bool status_from_app = false;       // the app has updated `status` at least once
  std::string store_state = "ok";     // "ok", "failing" (commits fail) or "full" (disk or max_mb)
  std::string store_error;
  std::vector<WebhookHealth> webhooks;
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
};

// Query parameters, decoded; a key given twice is a 400.
struct HttpQuery {
  std::map<std::string, std::string> values;
  bool has(const std::string& k) const { return values.count(k) != 0; }
  std::vector<std::string> list(const std::string& k) const;  // comma-separated, empty items dropped
};

HttpResponse api_error(int status, const std::string& code, const std::string& message);
// The camera's name in an answer: a "name" member in a JSON object, a name="..." label on every
// Prometheus sample (route_request() does it when ServiceParams::name is set).
void add_camera_name(HttpResponse& r, const std::string& name);
std::string label_metrics(const std::string& text, const std::string& name);

// Routes one request. A WebSocket upgrade that passed every check returns status 101 (and the
// parsed query in `query`): the caller takes the connection over.
HttpResponse route_request(evhttp_request* req, const ApiContext& ctx, HttpQuery& query);
// Sends `r` (adds the common headers) and counts it.
void send_response(evhttp_request* req, const HttpResponse& r, std::array<std::atomic<uint64_t>, 6>& by_class,
                   std::atomic<uint64_t>& errors);
// The Prometheus text exposition (version 0.0.4) of the context.
std::string prometheus_metrics(const ApiContext& ctx);

}  // namespace actiond::service
