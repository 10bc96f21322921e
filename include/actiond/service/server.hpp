#pragma once
// The service: REST API, WebSocket stream, webhooks, event store and metrics, all run by one
// libevent loop thread that owns every socket and the store (DESIGN.md "Threads").
//
// Use from the app:
//   service::Server server(config.service, option_table.values());
//   server.start();                      // opens the store, binds, starts the loop thread
//   ... pipeline thread:
//   uint64_t id = server.publish(event); // never blocks on I/O; 0 when refused
//   server.update_tracks(snapshots);     // people now (GET /tracks, /actions)
//   server.update_status(status);        // GET /health, /metrics
//   ... shutdown:
//   server.stop(std::chrono::seconds(5));
//
// publish(), update_tracks() and update_status() are safe from any one thread at the same time
// as the loop runs; they copy or move their argument under a short lock and wake the loop with
// event_active(). The loop commits each batch of published events to the store (one
// transaction) before it sends any of them to WebSocket clients or queues their webhooks, so a
// client never sees an event that a crash could lose.
#include "actiond/service/event.hpp"
#include "actiond/service/frame_picture.hpp"
#include "actiond/service/params.hpp"
#include "actiond/service/model_info.hpp"
#include "actiond/service/redact.hpp"
#include "actiond/service/token_file.hpp"

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace actiond::service {

// Counters for /metrics and for tests (a copy, taken on any thread).
struct ServiceCounters {
  uint64_t events_published = 0;     // accepted by publish()
  uint64_t events_refused = 0;       // publish() returned 0 (queue full or stopped)
  uint64_t events_committed = 0;     // in the store
  uint64_t http_requests = 0;
  uint64_t http_errors = 0;          // answered with status >= 400
  uint64_t ws_clients = 0;           // connected now
  uint64_t ws_messages_sent = 0;
  uint64_t ws_slow_disconnects = 0;  // clients dropped because their send buffer was full
  uint64_t webhook_deliveries = 0;   // delivered (2xx)
  uint64_t webhook_attempt_failures = 0;  // failed attempts (will be retried)
  uint64_t webhook_failures = 0;     // permanent failures (given up)
  uint64_t webhook_queued = 0;       // waiting now, every endpoint
  uint64_t store_events = 0;         // events in the store now
  uint64_t retention_deleted = 0;
};

class Server {
 public:
  // `config_values` is what GET /config shows (OptionTable::values()); secrets (webhook
  // secrets, tokens, URL credentials) are redacted before they are served.
  explicit Server(ServiceParams params, std::vector<std::pair<std::string, std::string>> config_values = {});
  ~Server();  // stop() with a short deadline when still running
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Reads the token file (refuses one that the world may read or write), opens and migrates the
  // store, binds `listen`, reloads undelivered webhooks and starts the loop thread. Throws
  // InputError with a clear message on any problem (bad listen address, port in use, ...).
  void start();
  // The bound TCP port (useful with listen port 0). Valid after start().
  int port() const;

  // Assigns the event its id, queues it for the loop and returns the id; 0 when not running or
  // when the queue is full (counted; a loop that stays behind so long is a bug). Never blocks on
  // I/O or the store.
  uint64_t publish(Event event);
  void update_tracks(std::vector<TrackSnapshot> tracks);
  void update_status(StatusSnapshot status);
  // The newest frame for GET /api/v1/frame.png: copied into a buffer the server keeps (no
  // allocation once it has the frame's size); encoded on the loop thread when a client asks.
  void update_frame(const FramePicture& picture);
  // What GET /api/v1/model shows; call before start().
  void set_model(ModelInfo model);
  // Replaces what GET /config shows (e.g. after a SIGHUP reload).
  void update_config_values(std::vector<std::pair<std::string, std::string>> values);

  // Commits every event still queued, closes WebSocket clients with 1001 (going away), keeps
  // delivering due webhooks until they are done or `deadline` passes (the rest stay in the
  // store for the next start), closes the store and joins the loop thread. Idempotent.
  void stop(std::chrono::milliseconds deadline = std::chrono::seconds(5));
  bool running() const;

  ServiceCounters counters() const;

  // What the store held at start() from earlier runs (valid after start()).
  struct PreviousRun {
    uint64_t max_track = 0;      // highest track id: this run's tracks continue above it
    double last_event_time = 0;  // time of the newest event (when a killed run was last heard of)
    std::vector<Event> open;     // its track_new / action_started that were never closed
  };
  const PreviousRun& previous_run() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Every check start() makes of the parameters without binding or opening anything (for
// --check-config): the token file, the listen address, store.sync, the webhooks. Throws
// InputError naming the first problem.
void check_service_params(const ServiceParams& p);

// The store path a ServiceParams resolves to ("" = $STATE_DIRECTORY/events.db, else
// ./actiond-events.db).
std::string resolve_store_path(const ServiceParams& p);

}  // namespace actiond::service
