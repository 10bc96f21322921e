#pragma once
// The event store: SQLite in WAL mode, so a committed event survives a crash of the process
// (kill -9); with synchronous=FULL also a crash of the machine. The schema is versioned by PRAGMA
// user_version with forward migrations. It also holds the webhook delivery queue, so that
// deliveries survive a restart (at-least-once, with the same webhook-id), and the MQTT cursors:
// per events topic, the last event the broker acknowledged (the events after it are its queue).
// One thread uses a store at a time (the service's loop thread).
#include "actiond/service/event.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

struct sqlite3;
struct sqlite3_stmt;

namespace actiond::service {

struct EventQuery {
  std::optional<double> since, until;   // on Event::time(), Unix seconds, inclusive
  std::optional<uint64_t> track;
  std::vector<std::string> actions;     // any of these; empty = all
  std::vector<EventType> types;         // any of these; empty = all
  std::optional<uint64_t> cursor;       // continue after this id (in the query's order)
  size_t limit = 100;
  bool newest_first = true;
};

struct WebhookDelivery {
  std::string endpoint;   // WebhookParams::queue_name()
  uint64_t event_id = 0;
  int attempts = 0;       // failed attempts so far
  double next_attempt = 0;  // Unix seconds
};

class EventStore {
 public:
  static constexpr int schema_version = 3;  // 2: the MQTT cursor; 3: person_down, person_up

  // Opens or creates the store and migrates it; throws InputError naming the file on failure
  // (unreadable, not a database, written by a newer actiond).
  // `full_sync`: synchronous=FULL (survives power loss) instead of NORMAL (survives a killed
  // process: in WAL mode a committed transaction is in the WAL before commit() returns).
  explicit EventStore(const std::string& path, bool full_sync = false);
  ~EventStore();
  EventStore(const EventStore&) = delete;
  EventStore& operator=(const EventStore&) = delete;

  // The id the next event gets: above every id ever stored, even deleted ones.
  uint64_t next_id() const;

  // Commits the events (ids already set) and their webhook deliveries in one transaction.
  void commit(const std::vector<Event>& events, const std::vector<WebhookDelivery>& deliveries);
  std::vector<Event> query(const EventQuery& q) const;
  std::optional<Event> get(uint64_t id) const;
  // The PNG stored with event `id` (Event::snapshot_png), or nullopt.
  std::optional<std::string> snapshot(uint64_t id) const;
  size_t count() const;

  // What a previous run left: the highest track id, the time of the newest event, and the
  // track_new / action_started events that were never closed (a killed run), oldest first.
  uint64_t max_track() const;
  double last_event_time() const;  // 0 when empty
  std::vector<Event> open_events(size_t limit = 10000) const;

  std::vector<WebhookDelivery> pending_deliveries() const;  // oldest event first
  void update_delivery(const WebhookDelivery& d);            // after a failed attempt
  void remove_delivery(const std::string& endpoint, uint64_t event_id);  // delivered or given up
  // Drops the queues of endpoints that are no longer configured; returns how many rows.
  size_t remove_deliveries_except(const std::vector<std::string>& endpoints);

  // The MQTT queue of an events topic is every stored event after its cursor (in id order).
  std::optional<uint64_t> mqtt_cursor(const std::string& topic) const;  // nullopt: never set
  void set_mqtt_cursor(const std::string& topic, uint64_t event_id);

  // Deletes events older than `max_age_s` before `now` (0 = no age limit), then, while the
  // database holds more than `max_bytes` (0 = no size limit), the oldest snapshots, the oldest
  // events without a pending webhook delivery, and last the oldest events. Returns the number
  // of events deleted.
  size_t apply_retention(double now, double max_age_s, int64_t max_bytes);
  int64_t size_bytes() const;  // bytes in use (pages not on the free list)
  // A hard limit of the file (SQLite's max_page_count): commits beyond it fail with "database or
  // disk is full", as on a full disk.
  void set_max_bytes(int64_t bytes);

  const std::string& path() const { return path_; }

 private:
  void exec(const char* sql) const;
  void migrate();
  std::string path_;
  sqlite3* db_ = nullptr;
};

}  // namespace actiond::service
