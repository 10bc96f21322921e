#pragma once
// Server::Impl, shared by the files of the server (not installed):
//   server.cpp            construction, start(), the producer threads' calls, the loop's timer
//   server_params.cpp     the checks of the parameters, the store path
//   server_listen.cpp     the listening socket: evhttp's setup, the bind, accept() errors
//   server_commit.cpp     publish(), the inbox committed to the store, retention
//   server_websocket.cpp  the WebSocket clients: takeover, broadcast, pings
//   server_http.cpp       the HTTP connections and their requests
//   server_shutdown.cpp   stop(), the drain, teardown()
#include "actiond/core/clock.hpp"
#include "actiond/service/event_store.hpp"
#include "actiond/service/http_api.hpp"
#include "actiond/service/latest_frame.hpp"
#include "actiond/service/listen_address.hpp"
#include "actiond/service/request_guard.hpp"
#include "actiond/service/server.hpp"
#include "actiond/service/webhook_dispatcher.hpp"
#include "actiond/service/websocket_session.hpp"

#include <array>
#include <atomic>
#include <chrono>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

struct event_base;
struct evhttp;
struct evhttp_bound_socket;
struct evhttp_request;
struct event;
struct bufferevent;
struct evconnlistener;

namespace actiond::service {

inline double mono_s() { return monotonic_ns() * 1e-9; }

struct Server::Impl {
  ServiceParams p;
  std::string token;

  // Shared with the producer threads (under mu).
  mutable std::mutex mu;
  std::deque<Event> inbox;
  std::vector<TrackSnapshot> tracks;
  double tracks_time = 0;
  StatusSnapshot status;
  std::vector<std::pair<std::string, std::string>> config_values;  // redacted
  ModelInfo model;  // set before start(), read-only after
  bool accepting = false;
  std::chrono::milliseconds stop_deadline{0};
  bool stop_requested = false;
  static constexpr size_t inbox_max = 65536;

  std::atomic<uint64_t> next_id{1};
  std::atomic<bool> running{false};
  std::atomic<int> bound_port{0};
  double started_mono = 0;
  Server::PreviousRun previous;

  // Counters (atomics: /metrics reads them on the loop, counters() on any thread).
  std::atomic<uint64_t> published{0}, refused{0}, committed{0}, http_requests{0}, http_errors{0},
      ws_clients{0}, ws_sent{0}, ws_slow{0}, ws_ping_timeouts{0}, store_events{0}, retention_deleted{0},
      accept_errors{0}, header_timeouts{0}, store_failures{0};
  std::array<std::atomic<uint64_t>, kEventTypeCount> events_by_type{};
  std::array<std::atomic<uint64_t>, 6> responses_by_class{};  // 1xx..5xx
  WebhookCounters wh;

  // Loop thread only.
  event_base* base = nullptr;
  evhttp* http = nullptr;
  evhttp_bound_socket* bound = nullptr;
  event* wake = nullptr;
  event* tick = nullptr;
  event* drain = nullptr;
  event* reap = nullptr;
  std::unique_ptr<EventStore> store;
  std::unique_ptr<WebhookDispatcher> webhooks;
  std::unordered_map<WebSocketSession*, std::unique_ptr<WebSocketSession>> sessions;
  std::vector<std::unique_ptr<WebSocketSession>> dead_sessions;
  struct Watch {
    double since;      // accepted, or last request dispatched (monotonic s)
    std::string peer;  // to recognise the fd
    bool requested;    // has made a request (counts against max_connections)
  };
  std::unordered_map<int, Watch> watches;  // HTTP connections (not WebSocket) by fd
  std::unordered_map<bufferevent*, std::unique_ptr<InputGuard>> guards;  // every HTTP connection's
  std::vector<Event> uncommitted;  // a failed commit keeps them here to retry (read under mu too)
  std::string store_state = "ok", store_error;  // of the last commit
  double last_store_log = -1e9;
  double status_mono = 0;  // when the app last updated the status (under mu)
  event* accept_resume = nullptr;
  struct evconnlistener* listener = nullptr;  // of `bound`
  double last_accept_log = -1e9;
  double last_full_retention = -1e9;
  double last_retention = 0, last_ping = 0;
  bool shutting_down = false;
  double shutdown_deadline = 0;
  std::thread thread;
  LatestFrame latest_frame;  // offered by the pipeline thread, encoded by the loop (its own lock)

  // server.cpp
  void open_loop();
  void add_loop_events();
  void loop();
  void on_wake();
  void on_tick_();
  // server_listen.cpp
  void listen(const ListenAddress& addr);
  void on_accept_error();
  void forget_listener();
  void stop_listening();
  // server_commit.cpp
  void open_store();
  void apply_retention();
  size_t round_events() const;
  std::vector<Event> next_batch();
  void process_inbox(bool all = false);
  void store_failed(const std::string& what, std::vector<Event>& waiting);
  // server_websocket.cpp
  void handle_stream(evhttp_request* req, const HttpQuery& q);
  void broadcast(const Event& e);
  void ping_clients(double now);
  // server_http.cpp
  void sweep_connections(double now);
  void handle(evhttp_request* req);
  InputGuard* guard_of(evhttp_request* req);
  ApiContext context();
  // server_shutdown.cpp
  void begin_shutdown();
  void teardown();
};

}  // namespace actiond::service
