#pragma once
// Parameters of the service module, loaded from the [service] section of the config file
// (bound in src/app/options_service.cpp; defaults here are the shipped defaults).
#include <string>
#include <vector>

namespace actiond::service {

// One alert webhook endpoint ([[service.webhooks]] in the config file).
struct WebhookParams {
  std::string name;    // names the endpoint's delivery queue in the store; "" = the url
  std::string url;     // http://host[:port]/path or https://...
  std::string secret;  // "whsec_<base64>" (Standard Webhooks); "" = unsigned deliveries
  // Event types sent (person_down / person_up: the fall alert and its end).
  std::vector<std::string> events = {"action_started", "action_ended", "person_down", "person_up"};
  std::vector<std::string> actions;  // action names sent; empty = every action
  double min_confidence = 0.0;       // events below this confidence are not sent
  // > 0: only events with a known duration (action_ended, track_lost) lasting at least this long.
  double min_duration_s = 0.0;
  bool verify_tls = true;  // verify the receiver's certificate and host name (https)
  std::string ca_file;     // extra CA certificates (PEM) to trust, e.g. a self-signed receiver

  const std::string& queue_name() const { return name.empty() ? url : name; }
};

struct ServiceParams {
  bool enabled = true;
  // The camera's name (the top-level `name`, resolved by the app; not a [service] key): in every
  // API answer, event and metric. "" = left out.
  std::string name;
  // host:port to listen on; port 0 = an ephemeral port (Server::port() tells which).
  std::string listen = "127.0.0.1:8080";
  // File holding the bearer token for REST and WebSocket; "" = no auth. Must not be
  // readable or writable by others (the daemon refuses to start otherwise).
  std::string token_file;
  std::vector<std::string> cors_origins;  // allowed browser origins ("*" = any); empty = no CORS

  // HTTP limits: hostile or broken clients get an error, never a stall or a crash.
  int max_header_bytes = 8192;  // request line + headers
  int max_body_bytes = 4096;    // the API takes no bodies; anything larger is refused (413)
  int max_uri_bytes = 2048;     // longer request targets get 414
  // Every connection must complete a request within this time of being accepted (or of its
  // previous request): slowloris-style dribbling is cut off. Also the idle keep-alive timeout.
  int request_timeout_s = 10;
  // A new connection must complete its first request head within this (idle connections that never
  // send a byte are closed this soon, and until then do not count against max_connections).
  int header_timeout_s = 5;
  int max_connections = 512;  // open HTTP connections with a request (WebSocket clients not included)
  // Per HTTP connection: bytes of pipelined requests waiting to be parsed; reading from a client
  // pauses above it (answers are written one at a time, so at most one waits per connection).
  int http_buffer_bytes = 65536;
  // Out of file descriptors (accept() fails with EMFILE/ENFILE): accepting pauses this long.
  int accept_pause_ms = 500;

  // WebSocket stream (/api/v1/stream).
  int ws_max_clients = 256;
  int ws_send_buffer_bytes = 262144;  // per client; a client further behind is disconnected
  int ws_max_message_bytes = 65536;   // largest client message (all fragments together)
  int ws_ping_interval_s = 30;        // server ping period; no traffic for 2 periods closes

  // Event store (SQLite, WAL).
  std::string store_path;  // "" = $STATE_DIRECTORY/events.db, else ./actiond-events.db
  // "normal": a commit survives the process being killed (kill -9, a crash), not power loss;
  // "full": also power loss, at the cost of an fsync per commit on the loop thread.
  std::string store_sync = "normal";
  double retention_days = 30.0;  // events older than this are deleted (0 = keep forever)
  int retention_max_mb = 256;    // and the oldest go while the store is larger (0 = no limit)
  // Hard limit of the store file (0 = none, the disk is the limit): beyond it commits fail as on
  // a full disk (the events wait in memory, /health says so). For tests and the soak bench.
  double store_max_mb = 0;

  // Webhook delivery (every endpoint).
  int webhook_timeout_s = 10;          // per attempt (connect + response)
  // The default schedule (1 s doubling to the 1-hour cap, 40 attempts) retries for about 28 hours
  // (Standard Webhooks suggests days, not minutes).
  int webhook_max_attempts = 40;       // then the delivery is a permanent failure
  double webhook_backoff_initial_s = 1.0;
  double webhook_backoff_max_s = 3600.0;  // cap of the exponential backoff
  // A Retry-After (429, 503) longer than this is cut to it.
  double webhook_retry_after_max_s = 3600.0;
  int webhook_queue_max = 10000;         // per endpoint; the oldest beyond it fail permanently
  std::vector<WebhookParams> webhooks;
};

}  // namespace actiond::service
