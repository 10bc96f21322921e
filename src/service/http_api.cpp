#include "actiond/service/http_api.hpp"

#include "actiond/service/web_view.hpp"

#include "actiond/core/clock.hpp"
#include "actiond/core/error.hpp"
#include "actiond/service/crypto.hpp"
#include "actiond/service/event_json.hpp"
#include "actiond/service/websocket_frame.hpp"
#include "actiond/version.hpp"

#include <event2/buffer.h>
#include <event2/http.h>
#include <event2/keyvalq_struct.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <optional>
#include <set>

namespace actiond::service {
namespace {

using nlohmann::json;
constexpr size_t max_param_bytes = 256;
constexpr size_t max_limit = 1000;
const char* const allow_methods = "GET, HEAD, OPTIONS";

const char* reason(int status) {
  switch (status) {
    case 101: return "Switching Protocols";
    case 200: return "OK";
    case 204: return "No Content";
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 411: return "Length Required";
    case 413: return "Payload Too Large";
    case 414: return "URI Too Long";
    case 417: return "Expectation Failed";
    case 426: return "Upgrade Required";
    case 431: return "Request Header Fields Too Large";
    case 500: return "Internal Server Error";
    case 503: return "Service Unavailable";
    case 505: return "HTTP Version Not Supported";
    default: return "Status";
  }
}

HttpResponse json_response(int status, const json& j) {
  HttpResponse r;
  r.status = status;
  r.body = j.dump();
  return r;
}

// A strict number: the whole text, finite.
bool parse_double(const std::string& s, double& out) {
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && end == s.data() + s.size() && std::isfinite(out);
}
bool parse_uint(const std::string& s, uint64_t& out) {
  if (s.empty() || s.size() > 19) return false;
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && end == s.data() + s.size();
}

struct BadRequest {
  std::string message;
};

std::string header(evhttp_request* req, const char* name) {
  const char* v = evhttp_find_header(evhttp_request_get_input_headers(req), name);
  return v ? v : "";
}

bool contains_token(std::string list, const std::string& token) {  // case-insensitive, comma list
  std::transform(list.begin(), list.end(), list.begin(), [](unsigned char c) { return std::tolower(c); });
  size_t start = 0;
  while (start <= list.size()) {
    size_t end = list.find(',', start);
    std::string item = list.substr(start, end == std::string::npos ? std::string::npos : end - start);
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (item == token) return true;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return false;
}

bool origin_allowed(const ServiceParams& p, const std::string& origin) {
  if (origin.empty()) return false;
  for (auto& o : p.cors_origins)
    if (o == "*" || o == origin) return true;
  return false;
}

// The value of `key` in the query, unvalidated (the first one; nullopt when absent or unparsable).
std::optional<std::string> raw_query_value(evhttp_request* req, const char* key) {
  const evhttp_uri* u = evhttp_request_get_evhttp_uri(req);
  const char* raw = u ? evhttp_uri_get_query(u) : nullptr;
  if (!raw || !*raw) return std::nullopt;
  evkeyvalq kv;
  kv.tqh_first = nullptr;
  kv.tqh_last = &kv.tqh_first;  // TAILQ_INIT
  std::optional<std::string> out;
  if (evhttp_parse_query_str(raw, &kv) == 0)
    if (const char* v = evhttp_find_header(&kv, key)) out = v;
  evhttp_clear_headers(&kv);
  return out;
}

HttpQuery parse_query(evhttp_request* req, const std::set<std::string>& allowed) {
  HttpQuery q;
  const evhttp_uri* u = evhttp_request_get_evhttp_uri(req);
  const char* raw = u ? evhttp_uri_get_query(u) : nullptr;
  if (!raw || !*raw) return q;
  evkeyvalq kv;
  kv.tqh_first = nullptr;
  kv.tqh_last = &kv.tqh_first;  // TAILQ_INIT
  if (evhttp_parse_query_str(raw, &kv) != 0) {
    evhttp_clear_headers(&kv);
    throw BadRequest{"malformed query string"};
  }
  std::string problem;
  for (evkeyval* e = kv.tqh_first; e && problem.empty(); e = e->next.tqe_next) {
    std::string k = e->key, v = e->value;
    if (!allowed.count(k)) {
      std::string list;
      for (auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      problem = "unknown parameter '" + k.substr(0, 64) + "'" + (list.empty() ? " (this endpoint takes none)" : " (expected " + list + ")");
    } else if (v.size() > max_param_bytes) {
      problem = "parameter '" + k + "' is longer than " + std::to_string(max_param_bytes) + " bytes";
    } else if (q.values.count(k)) {
      problem = "parameter '" + k + "' given twice";
    } else {
      q.values[k] = v;
    }
  }
  evhttp_clear_headers(&kv);
  if (!problem.empty()) throw BadRequest{problem};
  return q;
}

std::vector<EventType> parse_types(const HttpQuery& q) {
  std::vector<EventType> out;
  for (auto& t : q.list("type")) {
    try {
      out.push_back(event_type_from_string(t));
    } catch (const InputError& e) {
      throw BadRequest{std::string("type: ") + e.what()};
    }
  }
  return out;
}

// The problems that keep events from a consumer; none = healthy.
constexpr double kMqttAwayProblemS = 30;

std::vector<std::string> health_problems(const ApiContext& c) {
  std::vector<std::string> out;
  const auto& s = c.status;
  if (!s.camera_ok) {
    std::string why = "camera " + s.camera_state;
    if (s.last_frame_age_s >= 0 && s.camera_state != "starting")
      why += fmt::format(" (last frame {:.1f} s ago)", s.last_frame_age_s);
    out.push_back(why);
  }
  // The app refreshes the status 4 times a second, frames or not: silence is a stuck pipeline.
  if (c.status_from_app && c.status_age_s > 10)
    out.push_back(fmt::format("the pipeline has not reported for {:.0f} s", c.status_age_s));
  if (c.store_state != "ok") out.push_back("event store " + c.store_state + ": " + c.store_error);
  for (const auto& w : c.webhooks)
    if (w.state == "disabled") out.push_back("webhook '" + w.name + "' disabled: " + w.last_error);
  // A broker away for a moment (a restart, a reconnect) is what the store's queue is for; one
  // away for longer means MQTT consumers are not getting events.
  if (s.mqtt && !s.mqtt->connected && s.mqtt->disconnected_s > kMqttAwayProblemS)
    out.push_back(fmt::format("MQTT broker not connected for {:.0f} s ({} events queued in the store)",
                              s.mqtt->disconnected_s, s.mqtt->queued));
  return out;
}

HttpResponse get_health(const ApiContext& c) {
  const auto& s = c.status;
  const auto problems = health_problems(c);
  json hooks = json::array();
  for (const auto& w : c.webhooks)
    hooks.push_back({{"name", w.name},
                     {"state", w.state},
                     {"queued", w.queued},
                     {"last_status", w.last_status},
                     {"last_error", w.last_error}});
  json floor = s.floor_found ? json{{"camera_height_m", s.camera_height_m}, {"tilt_deg", s.camera_tilt_deg}}
                             : json(nullptr);
  const bool ok = problems.empty();
  json j = {{"status", !ok ? "degraded" : s.camera_state == "ended" ? "ended" : "ok"},
            {"problems", problems},
            {"camera", s.camera_state},
            {"camera_ok", s.camera_ok},
            {"last_frame_age_s", s.last_frame_age_s},
            {"source", s.source},
            {"model", s.model},
            {"fps", s.fps},
            {"frames", s.frames},
            {"dropped_frames", s.dropped_frames},
            {"people", s.people},
            {"floor", floor},
            {"store", {{"state", c.store_state}, {"error", c.store_error}, {"events", c.metrics.store_events},
                       {"waiting", c.metrics.events_waiting}}},
            {"stream", {{"clients", c.metrics.ws_clients}}},
            {"webhooks", hooks},
            {"mqtt", s.mqtt ? json{{"connected", s.mqtt->connected},
                                   {"disconnected_s", s.mqtt->disconnected_s},
                                   {"queued", s.mqtt->queued},
                                   {"acknowledged", s.mqtt->events_acked}}
                            : json(nullptr)},
            {"uptime_s", c.uptime_s},
            {"version", kVersion}};
  return json_response(ok ? 200 : 503, j);
}

HttpResponse get_tracks(const ApiContext& c) {
  json arr = json::array();
  for (auto& t : c.tracks) arr.push_back(to_json(t));
  return json_response(200, {{"time", c.tracks_time}, {"count", c.tracks.size()}, {"tracks", arr}});
}

HttpResponse get_actions(const ApiContext& c) {
  json arr = json::array();
  for (auto& t : c.tracks)
    if (!t.action.empty())
      arr.push_back({{"track", t.id}, {"action", t.action}, {"confidence", t.confidence}, {"since", t.since}});
  return json_response(200, {{"time", c.tracks_time}, {"actions", arr}});
}

HttpResponse get_events(const ApiContext& c, const HttpQuery& q) {
  EventQuery eq;
  auto number = [&](const char* k) -> std::optional<double> {
    if (!q.has(k)) return std::nullopt;
    double v;
    if (!parse_double(q.values.at(k), v)) throw BadRequest{std::string(k) + ": expected Unix seconds (a number)"};
    return v;
  };
  auto integer = [&](const char* k) -> std::optional<uint64_t> {
    if (!q.has(k)) return std::nullopt;
    uint64_t v;
    if (!parse_uint(q.values.at(k), v)) throw BadRequest{std::string(k) + ": expected a non-negative integer"};
    return v;
  };
  eq.since = number("since");
  eq.until = number("until");
  eq.track = integer("track");
  eq.cursor = integer("cursor");
  eq.actions = q.list("action");
  eq.types = parse_types(q);
  if (auto l = integer("limit")) {
    if (*l < 1 || *l > max_limit) throw BadRequest{"limit: expected 1.." + std::to_string(max_limit)};
    eq.limit = size_t(*l);
  }
  if (q.has("order")) {
    const std::string& o = q.values.at("order");
    if (o != "asc" && o != "desc") throw BadRequest{"order: expected asc or desc"};
    eq.newest_first = o == "desc";
  }
  if (eq.since && eq.until && *eq.since > *eq.until) throw BadRequest{"since is after until"};
  auto events = c.store->query(eq);
  json arr = json::array();
  for (auto& e : events) arr.push_back(to_json(e, c.params ? c.params->name : std::string()));
  json next = events.size() == eq.limit ? json(events.back().id) : json(nullptr);
  return json_response(200, {{"count", events.size()}, {"events", arr}, {"next_cursor", next}});
}

HttpResponse get_config(const ApiContext& c) {
  json obj = json::object();
  for (auto& [k, v] : c.config_values) obj[k] = v;
  return json_response(200, {{"config", obj}});
}

HttpResponse upgrade_stream(evhttp_request* req, const ApiContext& c, const HttpQuery& q) {
  if (!contains_token(header(req, "Upgrade"), "websocket") || !contains_token(header(req, "Connection"), "upgrade")) {
    HttpResponse r = api_error(426, "upgrade_required", "this endpoint is a WebSocket: send Upgrade: websocket");
    r.headers.emplace_back("Upgrade", "websocket");
    return r;
  }
  if (header(req, "Sec-WebSocket-Version") != "13") {
    HttpResponse r = api_error(426, "upgrade_required", "only WebSocket version 13 is supported");
    r.headers.emplace_back("Sec-WebSocket-Version", "13");
    return r;
  }
  if (!valid_websocket_key(header(req, "Sec-WebSocket-Key")))
    return api_error(400, "bad_request", "Sec-WebSocket-Key must be the base64 of 16 bytes");
  // Browsers always send Origin; a page from an origin not allowed must not read the stream
  // (cross-site WebSocket hijacking). Other clients send none.
  // The daemon's own web view (same origin: the page was served by this host) is always allowed.
  const std::string origin = header(req, "Origin"), host = header(req, "Host");
  const bool same_origin = !host.empty() && (origin == "http://" + host || origin == "https://" + host);
  if (!origin.empty() && !same_origin && !origin_allowed(*c.params, origin))
    return api_error(403, "forbidden", "origin '" + origin.substr(0, 100) + "' is not in service.cors_origins");
  parse_types(q);
  HttpResponse r;
  r.status = 101;  // the server answers the subprotocol (web_view.hpp) as it switches
  return r;
}

}  // namespace

std::vector<std::string> HttpQuery::list(const std::string& k) const {
  std::vector<std::string> out;
  auto it = values.find(k);
  if (it == values.end()) return out;
  const std::string& v = it->second;
  size_t start = 0;
  while (start <= v.size()) {
    size_t end = v.find(',', start);
    std::string item = v.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (!item.empty()) out.push_back(item);
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

HttpResponse api_error(int status, const std::string& code, const std::string& message) {
  return json_response(status, {{"error", code}, {"message", message}});
}

std::string label_metrics(const std::string& text, const std::string& name) {
  const std::string label = "name=\"" + name + "\"";
  std::string out;
  out.reserve(text.size() + text.size() / 4);
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string_view line(text.data() + pos, end - pos);
    if (line.empty() || line[0] == '#') {
      out += line;
    } else if (const size_t brace = line.find('{'); brace != std::string_view::npos && brace < line.find(' ')) {
      out += line.substr(0, brace + 1);
      out += label;
      if (line[brace + 1] != '}') out += ',';
      out += line.substr(brace + 1);
    } else {
      const size_t sp = line.find(' ');
      out += line.substr(0, sp);
      out += "{" + label + "}";
      if (sp != std::string_view::npos) out += line.substr(sp);
    }
    if (end < text.size()) out += '\n';
    pos = end + 1;
  }
  return out;
}

void add_camera_name(HttpResponse& r, const std::string& name) {
  if (r.content_type.rfind("text/plain", 0) == 0 && r.status == 200) {
    r.body = label_metrics(r.body, name);  // /metrics: a label on every sample
  } else if (r.content_type == "application/json" && !r.body.empty() && r.body[0] == '{') {
    json j = json::parse(r.body, nullptr, /*allow_exceptions=*/false);
    if (!j.is_object()) return;
    j["name"] = name;
    r.body = j.dump();
  }
}

HttpResponse route_request(evhttp_request* req, const ApiContext& c, HttpQuery& query) {
  const ServiceParams& p = *c.params;
  const char* uri = evhttp_request_get_uri(req);
  if (!uri) return api_error(400, "bad_request", "no request target");
  if (std::strlen(uri) > size_t(p.max_uri_bytes))
    return api_error(414, "uri_too_long", "the request target is longer than " + std::to_string(p.max_uri_bytes) + " bytes");
  const evhttp_uri* u = evhttp_request_get_evhttp_uri(req);
  const std::string path = u && evhttp_uri_get_path(u) ? evhttp_uri_get_path(u) : "";
  static const std::map<std::string, std::set<std::string>> routes = {
      {"/api/v1/health", {}},
      {"/api/v1/tracks", {}},
      {"/api/v1/actions", {}},
      {"/api/v1/events", {"since", "until", "track", "action", "type", "limit", "order", "cursor"}},
      {"/api/v1/config", {}},
      {"/api/v1/metrics", {}},
      {"/api/v1/stream", {"action", "type", "access_token"}},
      {"/api/v1/frame.png", {}},
      {"/api/v1/model", {}},
      {"/api/v1/events/{id}/snapshot.png", {}},
      {"/metrics", {}},  // the conventional Prometheus path; /api/v1/metrics is its alias
  };
  const std::optional<uint64_t> snapshot_id = snapshot_route(path);
  auto route = routes.find(snapshot_id ? "/api/v1/events/{id}/snapshot.png" : path);
  HttpResponse r;
  bool is_asset = false;  // a compiled-in file, served byte for byte (no camera name added)
  const std::string origin = header(req, "Origin");
  const bool cors = origin_allowed(p, origin);
  const auto cmd = evhttp_request_get_command(req);
  // The API is read-only everywhere: another method is a 405 whatever the path (CONNECT's target
  // is an authority, not a path).
  if (cmd != EVHTTP_REQ_GET && cmd != EVHTTP_REQ_HEAD && cmd != EVHTTP_REQ_OPTIONS) {
    r = api_error(405, "method_not_allowed", "the API is read-only: use GET");
    r.headers.emplace_back("Allow", allow_methods);
  } else if (const WebAsset* asset = find_web_asset(path); asset && cmd != EVHTTP_REQ_OPTIONS) {
    r = asset_response(*asset);  // the web view and the API document: no token (the page asks for it)
    is_asset = true;
  } else if (route == routes.end()) {
    r = api_error(404, "not_found", "no such endpoint: " + path.substr(0, 200) + " (the API is under /api/v1/)");
  } else if (cmd == EVHTTP_REQ_OPTIONS) {
    r.status = 204;
    r.content_type.clear();
    r.headers.emplace_back("Allow", allow_methods);
    if (cors) {
      r.headers.emplace_back("Access-Control-Allow-Methods", allow_methods);
      r.headers.emplace_back("Access-Control-Allow-Headers", "Authorization");
      r.headers.emplace_back("Access-Control-Max-Age", "600");
    }
  } else {
    try {
      // Authentication first: a client without the token learns nothing of the parameters.
      bool authorised = c.token->empty();
      if (!authorised) {
        const std::string auth = header(req, "Authorization");
        if (auth.size() > 7 && strncasecmp(auth.c_str(), "Bearer ", 7) == 0)
          authorised = constant_time_equal(auth.substr(7), *c.token);
        // Browsers cannot set headers on a WebSocket: the stream also takes the token as the
        // subprotocol bearer.TOKEN (the web view's way), or as ?access_token= (which ends up in logs).
        if (!authorised && path == "/api/v1/stream") {
          const std::string offered = subprotocol_token(header(req, "Sec-WebSocket-Protocol"));
          if (!offered.empty()) authorised = constant_time_equal(offered, *c.token);
          if (!authorised)
            if (auto t = raw_query_value(req, "access_token")) authorised = constant_time_equal(*t, *c.token);
        }
      }
      if (authorised) query = parse_query(req, route->second);
      if (!authorised) {
        r = api_error(401, "unauthorized", "a valid 'Authorization: Bearer TOKEN' header is required");
        r.headers.emplace_back("WWW-Authenticate", "Bearer realm=\"actiond\"");
      } else if (path == "/api/v1/health") {
        r = get_health(c);
      } else if (path == "/api/v1/tracks") {
        r = get_tracks(c);
      } else if (path == "/api/v1/actions") {
        r = get_actions(c);
      } else if (path == "/api/v1/events") {
        r = get_events(c, query);
      } else if (path == "/api/v1/config") {
        r = get_config(c);
      } else if (path == "/api/v1/frame.png") {
        r = c.frame ? get_frame_png(*c.frame, c.monotonic_s) : api_error(503, "no_frame", "no frame yet");
      } else if (path == "/api/v1/model") {
        r = get_model(c.model ? *c.model : ModelInfo{});
      } else if (snapshot_id) {
        r = get_event_snapshot(*c.store, *snapshot_id);
      } else if (path == "/api/v1/metrics" || path == "/metrics") {
        r.content_type = "text/plain; version=0.0.4; charset=utf-8";
        r.body = prometheus_metrics(c);
      } else {
        r = upgrade_stream(req, c, query);
        if (r.status == 101) return r;
      }
    } catch (const BadRequest& e) {
      r = api_error(400, "bad_request", e.message);
    }
  }
  if (!p.name.empty() && !is_asset) add_camera_name(r, p.name);
  if (cors) {
    r.headers.emplace_back("Access-Control-Allow-Origin", origin);
    r.headers.emplace_back("Vary", "Origin");
  }
  return r;
}

void send_response(evhttp_request* req, const HttpResponse& r, std::array<std::atomic<uint64_t>, 6>& by_class,
                   std::atomic<uint64_t>& errors) {
  evkeyvalq* h = evhttp_request_get_output_headers(req);
  if (!r.content_type.empty()) evhttp_add_header(h, "Content-Type", r.content_type.c_str());
  evhttp_add_header(h, "Cache-Control", "no-store");
  evhttp_add_header(h, "X-Content-Type-Options", "nosniff");
  for (auto& [k, v] : r.headers) evhttp_add_header(h, k.c_str(), v.c_str());
  evbuffer* body = evbuffer_new();
  if (evhttp_request_get_command(req) != EVHTTP_REQ_HEAD) evbuffer_add(body, r.body.data(), r.body.size());
  evhttp_send_reply(req, r.status, reason(r.status), body);
  evbuffer_free(body);
  ++by_class[size_t(std::clamp(r.status / 100, 1, 5))];
  if (r.status >= 400) ++errors;
}

std::string prometheus_metrics(const ApiContext& c) {
  const auto& s = c.status;
  const auto& m = c.metrics;
  std::string o;
  auto metric = [&](const char* name, const char* type, const char* help) {
    o += fmt::format("# HELP {} {}\n# TYPE {} {}\n", name, help, name, type);
  };
  metric("actiond_up", "gauge", "1 while the daemon runs");
  o += "actiond_up 1\n";
  metric("actiond_build_info", "gauge", "the daemon's version (always 1)");
  o += fmt::format("actiond_build_info{{version=\"{}\"}} 1\n", kVersion);
  metric("actiond_healthy", "gauge", "1 when /health answers 200 (events reach their consumers)");
  o += fmt::format("actiond_healthy {}\n", health_problems(c).empty() ? 1 : 0);
  metric("actiond_camera_state", "gauge", "1 for the input's current state");
  for (const char* st : {"starting", "connected", "stalled", "reconnecting", "playing", "ended", "failed"})
    o += fmt::format("actiond_camera_state{{state=\"{}\"}} {}\n", st, s.camera_state == st ? 1 : 0);
  metric("actiond_floor_found", "gauge", "1 once the detector has found the floor");
  o += fmt::format("actiond_floor_found {}\n", s.floor_found ? 1 : 0);
  if (s.floor_found) {
    metric("actiond_camera_height_meters", "gauge", "the camera's height above the floor it found");
    o += fmt::format("actiond_camera_height_meters {}\n", s.camera_height_m);
    metric("actiond_camera_tilt_degrees", "gauge", "how far the camera is pitched down, from the floor it found");
    o += fmt::format("actiond_camera_tilt_degrees {}\n", s.camera_tilt_deg);
  }
  metric("actiond_uptime_seconds", "gauge", "seconds since the service started");
  o += fmt::format("actiond_uptime_seconds {:.3f}\n", c.uptime_s);
  metric("actiond_camera_ok", "gauge", "1 when the camera (or input) delivers frames");
  o += fmt::format("actiond_camera_ok {}\n", s.camera_ok ? 1 : 0);
  metric("actiond_fps", "gauge", "frames processed per second over the last 5 s of wall time (0 when none flow)");
  o += fmt::format("actiond_fps {}\n", s.fps);
  metric("actiond_frames_total", "counter", "frames processed");
  o += fmt::format("actiond_frames_total {}\n", s.frames);
  metric("actiond_dropped_frames_total", "counter", "frames dropped because the pipeline fell behind");
  o += fmt::format("actiond_dropped_frames_total {}\n", s.dropped_frames);
  metric("actiond_people", "gauge", "people tracked now");
  o += fmt::format("actiond_people {}\n", s.people);
  metric("actiond_stage_latency_recent_seconds", "gauge", "seconds the last frame spent in each pipeline stage");
  for (auto& [stage, v] : s.stage_latency_s)
    o += fmt::format("actiond_stage_latency_recent_seconds{{stage=\"{}\"}} {}\n", stage, v);
  metric("actiond_stage_latency_seconds", "histogram", "seconds per frame spent in each pipeline stage");
  for (auto& [stage, h] : s.stage_histograms) {
    uint64_t cumulative = 0;
    for (size_t i = 0; i < h.bounds.size(); ++i) {
      cumulative += i < h.counts.size() ? h.counts[i] : 0;
      o += fmt::format("actiond_stage_latency_seconds_bucket{{stage=\"{}\",le=\"{}\"}} {}\n", stage, h.bounds[i],
                       cumulative);
    }
    o += fmt::format("actiond_stage_latency_seconds_bucket{{stage=\"{}\",le=\"+Inf\"}} {}\n", stage, h.count);
    o += fmt::format("actiond_stage_latency_seconds_sum{{stage=\"{}\"}} {}\n", stage, h.sum);
    o += fmt::format("actiond_stage_latency_seconds_count{{stage=\"{}\"}} {}\n", stage, h.count);
  }
  metric("actiond_events_total", "counter", "events committed to the store, by type");
  for (auto t : kEventTypes)
    o += fmt::format("actiond_events_total{{type=\"{}\"}} {}\n", to_string(t), m.events_by_type[size_t(t)]);
  metric("actiond_events_refused_total", "counter", "events refused because the service queue was full or stopped");
  o += fmt::format("actiond_events_refused_total {}\n", m.events_refused);
  metric("actiond_store_events", "gauge", "events in the store");
  o += fmt::format("actiond_store_events {}\n", m.store_events);
  metric("actiond_store_bytes", "gauge", "bytes of the store in use");
  o += fmt::format("actiond_store_bytes {}\n", m.store_bytes);
  metric("actiond_retention_deleted_total", "counter", "events deleted by retention");
  o += fmt::format("actiond_retention_deleted_total {}\n", m.retention_deleted);
  metric("actiond_http_requests_total", "counter", "HTTP requests handled");
  o += fmt::format("actiond_http_requests_total {}\n", m.http_requests);
  metric("actiond_http_responses_total", "counter", "HTTP responses by status class");
  for (int k = 1; k <= 5; ++k) o += fmt::format("actiond_http_responses_total{{code=\"{}xx\"}} {}\n", k, m.responses_by_class[k]);
  metric("actiond_websocket_clients", "gauge", "WebSocket stream clients connected");
  o += fmt::format("actiond_websocket_clients {}\n", m.ws_clients);
  metric("actiond_websocket_messages_total", "counter", "event messages sent to WebSocket clients");
  o += fmt::format("actiond_websocket_messages_total {}\n", m.ws_sent);
  metric("actiond_websocket_slow_disconnects_total", "counter", "WebSocket clients disconnected for not keeping up");
  o += fmt::format("actiond_websocket_slow_disconnects_total {}\n", m.ws_slow);
  metric("actiond_webhook_deliveries_total", "counter", "webhook deliveries acknowledged with 2xx");
  o += fmt::format("actiond_webhook_deliveries_total {}\n", m.webhook_delivered);
  metric("actiond_webhook_attempt_failures_total", "counter", "webhook attempts that failed and will be retried");
  o += fmt::format("actiond_webhook_attempt_failures_total {}\n", m.webhook_attempt_failures);
  metric("actiond_webhook_failures_total", "counter", "webhook deliveries given up (permanent failures)");
  o += fmt::format("actiond_webhook_failures_total {}\n", m.webhook_failures);
  metric("actiond_webhook_queue", "gauge", "webhook deliveries waiting");
  o += fmt::format("actiond_webhook_queue {}\n", m.webhook_queued);
  metric("actiond_webhook_endpoints_disabled", "gauge", "webhook endpoints disabled (the receiver answered 410 Gone)");
  o += fmt::format("actiond_webhook_endpoints_disabled {}\n", m.webhook_disabled);
  metric("actiond_webhook_skipped_disabled_total", "counter", "deliveries not queued because their endpoint is disabled");
  o += fmt::format("actiond_webhook_skipped_disabled_total {}\n", m.webhook_skipped);
  metric("actiond_webhook_endpoint_up", "gauge", "per endpoint: 1 unless disabled or its last attempt failed");
  for (const auto& w : c.webhooks)
    o += fmt::format("actiond_webhook_endpoint_up{{endpoint=\"{}\"}} {}\n", w.name, w.state == "ok" ? 1 : 0);
  metric("actiond_websocket_ping_timeouts_total", "counter", "WebSocket clients dropped for not answering pings");
  o += fmt::format("actiond_websocket_ping_timeouts_total {}\n", m.ws_ping_timeouts);
  metric("actiond_accept_errors_total", "counter", "accept() failures (e.g. out of file descriptors); accepting pauses");
  o += fmt::format("actiond_accept_errors_total {}\n", m.accept_errors);
  metric("actiond_http_header_timeouts_total", "counter", "connections closed for not completing a request in time");
  o += fmt::format("actiond_http_header_timeouts_total {}\n", m.header_timeouts);
  metric("actiond_store_ok", "gauge", "1 while commits to the event store succeed");
  o += fmt::format("actiond_store_ok {}\n", c.store_state == "ok" ? 1 : 0);
  metric("actiond_store_commit_failures_total", "counter", "failed commits to the event store (retried)");
  o += fmt::format("actiond_store_commit_failures_total {}\n", m.store_failures);
  metric("actiond_events_waiting", "gauge", "events published but not yet committed");
  o += fmt::format("actiond_events_waiting {}\n", m.events_waiting);
  if (s.mqtt) {
    const auto& q = *s.mqtt;
    metric("actiond_mqtt_connected", "gauge", "1 while a session with the MQTT broker is up");
    o += fmt::format("actiond_mqtt_connected {}\n", q.connected ? 1 : 0);
    metric("actiond_mqtt_disconnected_seconds", "gauge", "seconds without a broker session (0 while connected)");
    o += fmt::format("actiond_mqtt_disconnected_seconds {:.3f}\n", q.disconnected_s);
    metric("actiond_mqtt_connects_total", "counter", "sessions with the broker begun");
    o += fmt::format("actiond_mqtt_connects_total {}\n", q.connects);
    metric("actiond_mqtt_connect_failures_total", "counter", "connection attempts that failed (refused, unreachable, TLS, auth)");
    o += fmt::format("actiond_mqtt_connect_failures_total {}\n", q.connect_failures);
    metric("actiond_mqtt_events_sent_total", "counter", "event messages handed to the broker");
    o += fmt::format("actiond_mqtt_events_sent_total {}\n", q.events_sent);
    metric("actiond_mqtt_events_acked_total", "counter", "event messages the broker acknowledged");
    o += fmt::format("actiond_mqtt_events_acked_total {}\n", q.events_acked);
    metric("actiond_mqtt_events_skipped_total", "counter", "events skipped because more than mqtt.queue_max waited");
    o += fmt::format("actiond_mqtt_events_skipped_total {}\n", q.events_skipped);
    metric("actiond_mqtt_events_queued", "gauge", "events in the store not yet acknowledged by the broker");
    o += fmt::format("actiond_mqtt_events_queued {}\n", q.queued);
    metric("actiond_mqtt_state_messages_total", "counter", "retained state messages sent (tracks, counts, availability, discovery)");
    o += fmt::format("actiond_mqtt_state_messages_total {}\n", q.state_messages);
  }
  return o;
}

}  // namespace actiond::service
