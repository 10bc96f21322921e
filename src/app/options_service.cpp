#include "actiond/app/config.hpp"
#include "actiond/app/option_table.hpp"
#include "actiond/service/event.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <iterator>

namespace actiond::app {
namespace {

std::string string_list(const std::vector<std::string>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + toml_quote(v[i]);
  return s + "]";
}

// Reads one [[service.webhooks]] table; "" or the problem, naming the entry and key.
std::string parse_webhook(const toml::table& t, size_t index, service::WebhookParams& w) {
  const std::string where = fmt::format("webhooks[{}]", index);
  for (auto&& [k, v] : t) {
    const std::string key(k.str());
    auto text = [&](std::string& field) -> std::string {
      if (!v.is_string()) return where + "." + key + ": expected a string";
      field = v.as_string()->get();
      return "";
    };
    auto number = [&](double& field, double lo, double hi) -> std::string {
      double x;
      if (v.is_floating_point()) x = v.as_floating_point()->get();
      else if (v.is_integer()) x = double(v.as_integer()->get());
      else return where + "." + key + ": expected a number";
      if (!(x >= lo && x <= hi)) return fmt::format("{}.{}: {} is out of range [{}, {}]", where, key, x, lo, hi);
      field = x;
      return "";
    };
    auto list = [&](std::vector<std::string>& field) -> std::string {
      auto* arr = v.as_array();
      if (!arr) return where + "." + key + ": expected an array of strings";
      field.clear();
      for (auto& e : *arr) {
        if (!e.is_string()) return where + "." + key + ": expected an array of strings";
        field.push_back(e.as_string()->get());
      }
      return "";
    };
    std::string e;
    if (key == "name") e = text(w.name);
    else if (key == "url") e = text(w.url);
    else if (key == "secret") e = text(w.secret);
    else if (key == "events") e = list(w.events);
    else if (key == "actions") e = list(w.actions);
    else if (key == "min_confidence") e = number(w.min_confidence, 0.0, 1.0);
    else if (key == "min_duration_s") e = number(w.min_duration_s, 0.0, 86400.0);
    else if (key == "ca_file") e = text(w.ca_file);
    else if (key == "verify_tls") {
      if (!v.is_boolean()) e = where + ".verify_tls: expected true or false";
      else w.verify_tls = v.as_boolean()->get();
    } else {
      e = where + ": unknown key '" + key +
          "' (expected name, url, secret, events, actions, min_confidence, min_duration_s, verify_tls, ca_file)";
    }
    if (!e.empty()) return e;
  }
  if (w.url.empty()) return where + ": 'url' is required";
  if (w.url.rfind("http://", 0) != 0 && w.url.rfind("https://", 0) != 0)
    return where + ".url: expected http://... or https://..., got '" + w.url + "'";
  if (!w.secret.empty() && w.secret.rfind("whsec_", 0) != 0)
    return where + ".secret: expected \"whsec_\" followed by base64 (Standard Webhooks)";
  for (auto& ev : w.events)
    if (std::none_of(std::begin(service::kEventTypes), std::end(service::kEventTypes),
                     [&](service::EventType t) { return ev == service::to_string(t); }))
      return where + ".events: '" + ev +
             "' is not one of track_new, track_lost, action_started, action_ended, person_down, person_up";
  return "";
}

std::string dump_webhooks(const std::vector<service::WebhookParams>& hooks) {
  if (hooks.empty()) {
    return "# [[service.webhooks]]                # one table per endpoint; repeat for more\n"
           "# name = \"alerts\"                     # names its delivery queue in the store (default: the url)\n"
           "# url = \"https://alerts.example.com/actiond\"\n"
           "# secret = \"whsec_MfKQ9r8GKYqrTwjUPD8ILPZIo2LaLaSw\"  # Standard Webhooks signing secret\n"
           "# events = [\"action_started\", \"action_ended\", \"person_down\", \"person_up\"]  # also track_new track_lost\n"
           "# actions = [\"sitting_down\", \"pointing\"]  # the model's classes; empty = every action\n"
           "# min_confidence = 0.6\n"
           "# min_duration_s = 0.0                # > 0: only events that lasted this long (action_ended)\n"
           "# verify_tls = true\n"
           "# ca_file = \"\"                        # extra CA certificates (PEM) for a private receiver\n";
  }
  std::string s;
  for (const auto& w : hooks) {
    s += "[[service.webhooks]]\n";
    if (!w.name.empty()) s += "name = " + toml_quote(w.name) + "\n";
    s += "url = " + toml_quote(w.url) + "\n";
    if (!w.secret.empty()) s += "secret = " + toml_quote(w.secret) + "\n";
    s += "events = " + string_list(w.events) + "\n";
    s += "actions = " + string_list(w.actions) + "\n";
    s += fmt::format("min_confidence = {}\nmin_duration_s = {}\n", w.min_confidence, w.min_duration_s);
    s += std::string("verify_tls = ") + (w.verify_tls ? "true" : "false") + "\n";
    if (!w.ca_file.empty()) s += "ca_file = " + toml_quote(w.ca_file) + "\n";
  }
  return s;
}

}  // namespace

void bind_service_options(OptionTable& t, service::ServiceParams& p) {
  t.section("service", "REST API, WebSocket stream, webhooks and event store (one event loop thread)");
  t.add("enabled", p.enabled, "serve the API (false: headless, events only on stdout)");
  t.add("listen", p.listen, "HOST:PORT to listen on; keep 127.0.0.1 unless the API must be reachable from the network");
  t.add("token_file", p.token_file,
        "file with the bearer token required by REST and WebSocket (\"\" = no auth); must not be world-readable");
  t.add("cors_origins", p.cors_origins, "browser origins allowed to call the API (\"*\" = any); empty = no CORS");
  t.add("max_header_bytes", p.max_header_bytes, 1024, 1 << 20, "largest request line + headers, bytes");
  t.add("max_body_bytes", p.max_body_bytes, 0, 1 << 20, "largest request body, bytes (the API takes none)");
  t.add("max_uri_bytes", p.max_uri_bytes, 64, 65536, "longest request target, bytes (longer: 414)");
  t.add("request_timeout_s", p.request_timeout_s, 1, 3600,
        "a connection must complete each request within this many seconds (slow clients are cut off)");
  t.add("header_timeout_s", p.header_timeout_s, 1, 3600,
        "a new connection must send its first request head within this many seconds (idle ones are closed)");
  t.add("max_connections", p.max_connections, 1, 65536,
        "open HTTP connections with a request at most (WebSocket clients and not-yet-talking ones apart)");
  t.add("http_buffer_bytes", p.http_buffer_bytes, 4096, 64 << 20,
        "per connection: pipelined request bytes waiting to be parsed; reading pauses above it");
  t.add("accept_pause_ms", p.accept_pause_ms, 10, 60000,
        "out of file descriptors: stop accepting for this long, then try again (counted, logged once a minute)");
  t.add_custom("webhooks", "alert webhooks: JSON POST with Standard Webhooks signatures, retried with backoff",
               [&p](const toml::node& n) -> std::string {
                 auto* arr = n.as_array();
                 if (!arr || !arr->is_array_of_tables())
                   return "expected an array of tables ([[service.webhooks]])";
                 std::vector<service::WebhookParams> hooks;
                 for (size_t i = 0; i < arr->size(); ++i) {
                   service::WebhookParams w;
                   if (std::string e = parse_webhook(*arr->get(i)->as_table(), i, w); !e.empty()) return e;
                   hooks.push_back(std::move(w));
                 }
                 p.webhooks = std::move(hooks);
                 return "";
               },
               [&p] { return dump_webhooks(p.webhooks); });

  t.section("service.websocket", "WebSocket stream /api/v1/stream");
  t.add("max_clients", p.ws_max_clients, 1, 65536, "clients at most");
  t.add("send_buffer_bytes", p.ws_send_buffer_bytes, 4096, 64 << 20,
        "per client: a client further behind than this is disconnected");
  t.add("max_message_bytes", p.ws_max_message_bytes, 125, 16 << 20, "largest message a client may send");
  t.add("ping_interval_s", p.ws_ping_interval_s, 0, 3600, "server ping period; 2 periods without traffic close (0 = off)");

  t.section("service.store", "event store (SQLite, WAL): every event is committed before it is published");
  t.add("path", p.store_path, "database file (\"\" = $STATE_DIRECTORY/events.db, else ./actiond-events.db)");
  t.add("sync", p.store_sync, "normal: commits survive a killed process; full: also power loss (fsync per commit)",
        {"normal", "full"});
  t.add("retention_days", p.retention_days, 0.0, 36500.0, "delete events older than this (0 = keep forever)");
  t.add("retention_max_mb", p.retention_max_mb, 0, 1 << 20, "and while larger than this delete the oldest snapshots, then events (those a webhook still waits for last; 0 = no limit)");
  t.add("max_mb", p.store_max_mb, 0.0, double(1 << 20),
        "hard limit of the store file (0 = the disk): beyond it commits fail as on a full disk and events wait in memory");

  t.section("service.webhook_delivery", "how webhooks are delivered (every endpoint)");
  t.add("timeout_s", p.webhook_timeout_s, 1, 600, "per attempt: connect, send, response");
  t.add("max_attempts", p.webhook_max_attempts, 1, 1000, "attempts before a delivery fails for good (counted, logged); the default schedule spans ~28 h");
  t.add("backoff_initial_s", p.webhook_backoff_initial_s, 0.01, 3600.0, "delay before the first retry; doubles each time");
  t.add("backoff_max_s", p.webhook_backoff_max_s, 0.01, 86400.0, "cap of the retry delay");
  t.add("retry_after_max_s", p.webhook_retry_after_max_s, 0.0, 86400.0,
        "honour a receiver's Retry-After (429, 503) up to this many seconds");
  t.add("queue_max", p.webhook_queue_max, 1, 10000000, "deliveries waiting per endpoint at most (the oldest fail beyond)");
}

}  // namespace actiond::app
