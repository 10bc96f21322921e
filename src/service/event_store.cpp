#include "actiond/service/event_store.hpp"

#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <cmath>

namespace actiond::service {
namespace {

// A prepared statement that finalises itself; errors name the store file.
class Statement {
 public:
  Statement(sqlite3* db, const std::string& path, const std::string& sql) : db_(db), path_(path) {
    if (sqlite3_prepare_v2(db, sql.c_str(), int(sql.size()), &st_, nullptr) != SQLITE_OK)
      throw InputError("event store " + path + ": " + sqlite3_errmsg(db));
  }
  ~Statement() { sqlite3_finalize(st_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  void bind(int i, int64_t v) { sqlite3_bind_int64(st_, i, v); }
  void bind(int i, double v) { sqlite3_bind_double(st_, i, v); }
  void bind(int i, const std::string& v) { sqlite3_bind_text(st_, i, v.data(), int(v.size()), SQLITE_TRANSIENT); }
  void bind_null(int i) { sqlite3_bind_null(st_, i); }
  // True while there is a row.
  bool step() {
    int rc = sqlite3_step(st_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw InputError("event store " + path_ + ": " + sqlite3_errmsg(db_));
  }
  void run() {
    step();
    sqlite3_reset(st_);
    sqlite3_clear_bindings(st_);
  }
  void bind_blob(int i, const std::string& v) { sqlite3_bind_blob(st_, i, v.data(), int(v.size()), SQLITE_TRANSIENT); }
  std::string blob(int c) const {
    auto* p = static_cast<const char*>(sqlite3_column_blob(st_, c));
    return p ? std::string(p, size_t(sqlite3_column_bytes(st_, c))) : std::string();
  }
  int64_t i64(int c) const { return sqlite3_column_int64(st_, c); }
  double f64(int c) const { return sqlite3_column_double(st_, c); }
  bool null(int c) const { return sqlite3_column_type(st_, c) == SQLITE_NULL; }
  std::string text(int c) const {
    auto* p = sqlite3_column_text(st_, c);
    return p ? std::string(reinterpret_cast<const char*>(p), size_t(sqlite3_column_bytes(st_, c))) : std::string();
  }

 private:
  sqlite3* db_;
  const std::string& path_;
  sqlite3_stmt* st_ = nullptr;
};

constexpr const char* event_columns =
    "id, type, track, action, confidence, start_time, end_time, x, y, z, "
    // `id` unqualified: the snapshots table has none, so it is the outer row's, whatever the
    // outer query calls the events table (open_events() names it `e`).
    "EXISTS (SELECT 1 FROM event_snapshots WHERE event_id = id)";

Event read_event(const Statement& s) {
  Event e;
  e.id = uint64_t(s.i64(0));
  try {
    e.type = event_type_from_string(s.text(1));
  } catch (const InputError&) {
    e.type = EventType::action_started;  // unreachable: the CHECK constraint keeps the names valid
  }
  e.track = uint64_t(s.i64(2));
  e.action = s.text(3);
  e.confidence = s.f64(4);
  e.start_time = s.f64(5);
  if (!s.null(6)) e.end_time = s.f64(6);
  e.position = {float(s.f64(7)), float(s.f64(8)), float(s.f64(9))};
  e.has_snapshot = s.i64(10) != 0;
  return e;
}

}  // namespace

EventStore::EventStore(const std::string& path, bool full_sync) : path_(path) {
  int rc = sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw InputError("event store " + path + ": cannot open: " + msg);
  }
  sqlite3_busy_timeout(db_, 2000);
  try {
    // auto_vacuum must be chosen before the first table exists; incremental lets retention
    // give pages back to the file system.
    exec("PRAGMA auto_vacuum = INCREMENTAL");
    exec("PRAGMA journal_mode = WAL");
    // NORMAL in WAL mode: the commit is in the WAL (in the OS) when commit() returns, so it
    // survives the process dying; FULL adds an fsync per commit for power loss.
    exec(full_sync ? "PRAGMA synchronous = FULL" : "PRAGMA synchronous = NORMAL");
    exec("PRAGMA foreign_keys = ON");
    migrate();
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

EventStore::~EventStore() {
  if (db_) {
    // Leave a compact main file behind; errors here only cost a larger WAL at the next start.
    sqlite3_exec(db_, "PRAGMA wal_checkpoint(TRUNCATE)", nullptr, nullptr, nullptr);
    sqlite3_close(db_);
  }
}

void EventStore::exec(const char* sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : sqlite3_errmsg(db_);
    sqlite3_free(err);
    throw InputError("event store " + path_ + ": " + msg);
  }
}

void EventStore::migrate() {
  int version = 0;
  {
    Statement s(db_, path_, "PRAGMA user_version");
    if (s.step()) version = int(s.i64(0));
  }
  if (version > schema_version)
    throw InputError("event store " + path_ + ": schema version " + std::to_string(version) +
                     " was written by a newer actiond (this one knows up to " + std::to_string(schema_version) + ")");
  // Each step moves the schema one version forward, inside one transaction.
  if (version < 1) {
    exec("BEGIN IMMEDIATE");
    try {
      exec(R"(CREATE TABLE events (
                id INTEGER PRIMARY KEY AUTOINCREMENT,
                type TEXT NOT NULL CHECK (type IN ('track_new','track_lost','action_started','action_ended')),
                track INTEGER NOT NULL,
                action TEXT NOT NULL,
                confidence REAL NOT NULL,
                start_time REAL NOT NULL,
                end_time REAL,
                time REAL NOT NULL,
                x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL,
                committed REAL NOT NULL))");
      exec("CREATE INDEX events_time ON events(time)");
      exec("CREATE INDEX events_track ON events(track, id)");
      exec(R"(CREATE TABLE webhook_queue (
                endpoint TEXT NOT NULL,
                event_id INTEGER NOT NULL REFERENCES events(id) ON DELETE CASCADE,
                attempts INTEGER NOT NULL DEFAULT 0,
                next_attempt REAL NOT NULL,
                PRIMARY KEY (endpoint, event_id)))");
      exec("PRAGMA user_version = 1");
      exec("COMMIT");
    } catch (...) {
      sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
      throw;
    }
  }
  if (version < 2) {
    // A cursor per MQTT events topic instead of a row per event: the events table already holds
    // the queue, in order; acknowledging moves one number.
    exec("BEGIN IMMEDIATE");
    try {
      exec("CREATE TABLE mqtt_cursor (topic TEXT PRIMARY KEY, event_id INTEGER NOT NULL)");
      exec("PRAGMA user_version = 2");
      exec("COMMIT");
    } catch (...) {
      sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
      throw;
    }
  }
  if (version < 3) {
    // person_down / person_up: a CHECK cannot be altered, so the table is rebuilt (SQLite's
    // "other kinds of table schema changes": foreign keys off, so that dropping the old table
    // does not cascade into the webhook queue, which then refers to the new one by name).
    exec("PRAGMA foreign_keys = OFF");
    exec("BEGIN IMMEDIATE");
    try {
      exec(R"(CREATE TABLE events_v2 (
                id INTEGER PRIMARY KEY AUTOINCREMENT,
                type TEXT NOT NULL CHECK (type IN ('track_new','track_lost','action_started','action_ended',
                                                   'person_down','person_up')),
                track INTEGER NOT NULL,
                action TEXT NOT NULL,
                confidence REAL NOT NULL,
                start_time REAL NOT NULL,
                end_time REAL,
                time REAL NOT NULL,
                x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL,
                committed REAL NOT NULL))");
      exec("INSERT INTO events_v2 SELECT * FROM events");
      // Ids must stay unique across the rebuild (sqlite_sequence keeps the largest ever used).
      exec("UPDATE sqlite_sequence SET seq = (SELECT seq FROM sqlite_sequence WHERE name = 'events') "
           "WHERE name = 'events_v2' AND EXISTS (SELECT 1 FROM sqlite_sequence WHERE name = 'events')");
      exec("INSERT INTO sqlite_sequence (name, seq) SELECT 'events_v2', seq FROM sqlite_sequence "
           "WHERE name = 'events' AND NOT EXISTS (SELECT 1 FROM sqlite_sequence WHERE name = 'events_v2')");
      exec("DROP TABLE events");
      exec("ALTER TABLE events_v2 RENAME TO events");
      exec("CREATE INDEX events_time ON events(time)");
      exec("CREATE INDEX events_track ON events(track, id)");
      exec("PRAGMA user_version = 3");
      exec("COMMIT");
    } catch (...) {
      sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
      exec("PRAGMA foreign_keys = ON");
      throw;
    }
    exec("PRAGMA foreign_keys = ON");
  }
  // Event snapshots: a table beside the events that only adds (a store without it gains it, an
  // older actiond ignores it), so it needs no schema version; deleted with its event.
  exec(R"(CREATE TABLE IF NOT EXISTS event_snapshots (
            event_id INTEGER PRIMARY KEY REFERENCES events(id) ON DELETE CASCADE,
            png BLOB NOT NULL))");
}

uint64_t EventStore::next_id() const {
  // sqlite_sequence keeps the largest id ever used by an AUTOINCREMENT table, so ids stay unique
  // after retention deleted the newest rows too.
  Statement s(db_, path_, "SELECT COALESCE((SELECT seq FROM sqlite_sequence WHERE name = 'events'), 0)");
  s.step();
  return uint64_t(s.i64(0)) + 1;
}

void EventStore::commit(const std::vector<Event>& events, const std::vector<WebhookDelivery>& deliveries) {
  if (events.empty() && deliveries.empty()) return;
  exec("BEGIN IMMEDIATE");
  try {
    Statement ins(db_, path_,
                  "INSERT INTO events (id, type, track, action, confidence, start_time, end_time, time, x, y, z, "
                  "committed) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, (julianday('now') - 2440587.5) * 86400.0)");
    for (const Event& e : events) {
      ins.bind(1, int64_t(e.id));
      ins.bind(2, std::string(to_string(e.type)));
      ins.bind(3, int64_t(e.track));
      ins.bind(4, e.action);
      ins.bind(5, e.confidence);
      ins.bind(6, e.start_time);
      if (e.end_time) ins.bind(7, *e.end_time);
      else ins.bind_null(7);
      ins.bind(8, e.time());
      ins.bind(9, double(e.position.x()));
      ins.bind(10, double(e.position.y()));
      ins.bind(11, double(e.position.z()));
      ins.run();
      if (!e.snapshot_png.empty()) {
        Statement snap(db_, path_, "INSERT INTO event_snapshots (event_id, png) VALUES (?1, ?2)");
        snap.bind(1, int64_t(e.id));
        snap.bind_blob(2, e.snapshot_png);
        snap.run();
      }
    }
    Statement q(db_, path_, "INSERT OR IGNORE INTO webhook_queue (endpoint, event_id, attempts, next_attempt) VALUES (?1, ?2, ?3, ?4)");
    for (const auto& d : deliveries) {
      q.bind(1, d.endpoint);
      q.bind(2, int64_t(d.event_id));
      q.bind(3, int64_t(d.attempts));
      q.bind(4, d.next_attempt);
      q.run();
    }
    exec("COMMIT");
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

std::vector<Event> EventStore::query(const EventQuery& q) const {
  std::string sql = std::string("SELECT ") + event_columns + " FROM events WHERE 1";
  int n = 0;
  if (q.since) sql += " AND time >= ?" + std::to_string(++n);
  if (q.until) sql += " AND time <= ?" + std::to_string(++n);
  if (q.track) sql += " AND track = ?" + std::to_string(++n);
  if (q.cursor) sql += std::string(" AND id ") + (q.newest_first ? "<" : ">") + " ?" + std::to_string(++n);
  auto in_list = [&](const char* col, size_t count) {
    if (!count) return;
    sql += std::string(" AND ") + col + " IN (";
    for (size_t i = 0; i < count; ++i) sql += (i ? ", ?" : "?") + std::to_string(++n);
    sql += ")";
  };
  in_list("action", q.actions.size());
  in_list("type", q.types.size());
  sql += std::string(" ORDER BY id ") + (q.newest_first ? "DESC" : "ASC") + " LIMIT ?" + std::to_string(++n);
  Statement s(db_, path_, sql);
  int i = 0;
  if (q.since) s.bind(++i, *q.since);
  if (q.until) s.bind(++i, *q.until);
  if (q.track) s.bind(++i, int64_t(*q.track));
  if (q.cursor) s.bind(++i, int64_t(*q.cursor));
  for (auto& a : q.actions) s.bind(++i, a);
  for (auto t : q.types) s.bind(++i, std::string(to_string(t)));
  s.bind(++i, int64_t(q.limit));
  std::vector<Event> out;
  while (s.step()) out.push_back(read_event(s));
  return out;
}

std::optional<Event> EventStore::get(uint64_t id) const {
  Statement s(db_, path_, std::string("SELECT ") + event_columns + " FROM events WHERE id = ?1");
  s.bind(1, int64_t(id));
  if (!s.step()) return std::nullopt;
  return read_event(s);
}

std::optional<std::string> EventStore::snapshot(uint64_t id) const {
  Statement s(db_, path_, "SELECT png FROM event_snapshots WHERE event_id = ?1");
  s.bind(1, int64_t(id));
  if (!s.step()) return std::nullopt;
  return s.blob(0);
}

size_t EventStore::count() const {
  Statement s(db_, path_, "SELECT COUNT(*) FROM events");
  s.step();
  return size_t(s.i64(0));
}

uint64_t EventStore::max_track() const {
  Statement s(db_, path_, "SELECT COALESCE(MAX(track), 0) FROM events");
  s.step();
  return uint64_t(s.i64(0));
}

double EventStore::last_event_time() const {
  Statement s(db_, path_, "SELECT COALESCE(MAX(time), 0) FROM events");
  s.step();
  return s.f64(0);
}

std::vector<Event> EventStore::open_events(size_t limit) const {
  Statement s(db_, path_,
              std::string("SELECT ") + event_columns +
                  " FROM events e WHERE (e.type = 'track_new' AND NOT EXISTS (SELECT 1 FROM events l WHERE "
                  "l.track = e.track AND l.id > e.id AND l.type = 'track_lost')) OR (e.type = 'action_started' AND "
                  "NOT EXISTS (SELECT 1 FROM events l WHERE l.track = e.track AND l.id > e.id AND ((l.type = "
                  "'action_ended' AND l.action = e.action) OR l.type = 'track_lost'))) ORDER BY e.id LIMIT ?1");
  s.bind(1, int64_t(limit));
  std::vector<Event> out;
  while (s.step()) out.push_back(read_event(s));
  return out;
}

std::vector<WebhookDelivery> EventStore::pending_deliveries() const {
  Statement s(db_, path_, "SELECT endpoint, event_id, attempts, next_attempt FROM webhook_queue ORDER BY event_id");
  std::vector<WebhookDelivery> out;
  while (s.step()) out.push_back({s.text(0), uint64_t(s.i64(1)), int(s.i64(2)), s.f64(3)});
  return out;
}

void EventStore::update_delivery(const WebhookDelivery& d) {
  Statement s(db_, path_, "UPDATE webhook_queue SET attempts = ?1, next_attempt = ?2 WHERE endpoint = ?3 AND event_id = ?4");
  s.bind(1, int64_t(d.attempts));
  s.bind(2, d.next_attempt);
  s.bind(3, d.endpoint);
  s.bind(4, int64_t(d.event_id));
  s.run();
}

void EventStore::remove_delivery(const std::string& endpoint, uint64_t event_id) {
  Statement s(db_, path_, "DELETE FROM webhook_queue WHERE endpoint = ?1 AND event_id = ?2");
  s.bind(1, endpoint);
  s.bind(2, int64_t(event_id));
  s.run();
}

size_t EventStore::remove_deliveries_except(const std::vector<std::string>& endpoints) {
  std::string sql = "DELETE FROM webhook_queue WHERE endpoint NOT IN (";
  for (size_t i = 0; i < endpoints.size(); ++i) sql += i ? ", ?" : "?";
  sql += ")";
  Statement s(db_, path_, sql);
  for (size_t i = 0; i < endpoints.size(); ++i) s.bind(int(i + 1), endpoints[i]);
  s.run();
  return size_t(sqlite3_changes(db_));
}

std::optional<uint64_t> EventStore::mqtt_cursor(const std::string& topic) const {
  Statement s(db_, path_, "SELECT event_id FROM mqtt_cursor WHERE topic = ?1");
  s.bind(1, topic);
  if (!s.step()) return std::nullopt;
  return uint64_t(s.i64(0));
}

void EventStore::set_mqtt_cursor(const std::string& topic, uint64_t event_id) {
  Statement s(db_, path_,
              "INSERT INTO mqtt_cursor (topic, event_id) VALUES (?1, ?2) "
              "ON CONFLICT(topic) DO UPDATE SET event_id = excluded.event_id");
  s.bind(1, topic);
  s.bind(2, int64_t(event_id));
  s.run();
}

int64_t EventStore::size_bytes() const {
  auto pragma = [&](const char* sql) {
    Statement s(db_, path_, sql);
    s.step();
    return s.i64(0);
  };
  return (pragma("PRAGMA page_count") - pragma("PRAGMA freelist_count")) * pragma("PRAGMA page_size");
}

void EventStore::set_max_bytes(int64_t bytes) {
  Statement ps(db_, path_, "PRAGMA page_size");
  ps.step();
  const int64_t pages = std::max<int64_t>(16, bytes / std::max<int64_t>(512, ps.i64(0)));
  exec(("PRAGMA max_page_count = " + std::to_string(pages)).c_str());
}

size_t EventStore::apply_retention(double now, double max_age_s, int64_t max_bytes) {
  size_t deleted = 0, pictures = 0;
  if (max_age_s > 0) {
    Statement s(db_, path_, "DELETE FROM events WHERE time < ?1");
    s.bind(1, now - max_age_s);
    s.run();
    deleted += size_t(sqlite3_changes(db_));
  }
  if (max_bytes > 0) {
    // Over the size limit, give up what matters least first: the oldest pictures (an event
    // without its snapshot is still the event), then the oldest events nobody waits for, and
    // only when that is not enough the oldest events a webhook has not yet received (a receiver
    // away longer than the store can hold). Each step takes a tenth (at least 100 rows) at a time.
    auto shrink = [&](const char* sql, size_t rows) {
      size_t done = 0;
      for (int guard = 0; guard < 100 && size_bytes() > max_bytes; ++guard) {
        Statement s(db_, path_, sql);
        s.bind(1, int64_t(std::max<size_t>(100, rows / 10)));
        s.run();
        const size_t n = size_t(sqlite3_changes(db_));
        if (n == 0) break;
        done += n;
      }
      return done;
    };
    pictures = shrink("DELETE FROM event_snapshots WHERE event_id IN "
                      "(SELECT event_id FROM event_snapshots ORDER BY event_id LIMIT ?1)",
                      count());
    deleted += shrink("DELETE FROM events WHERE id IN (SELECT id FROM events WHERE id NOT IN "
                      "(SELECT event_id FROM webhook_queue) ORDER BY id LIMIT ?1)",
                      count());
    const size_t waiting = shrink("DELETE FROM events WHERE id IN (SELECT id FROM events ORDER BY id LIMIT ?1)", count());
    if (waiting)
      log::get("service")->warn(
          "event store: over its size limit, retention deleted {} events still waiting for a webhook delivery",
          waiting);
    deleted += waiting;
  }
  if (deleted || pictures) {
    exec("PRAGMA incremental_vacuum");
    log::get("service")->info("event store: retention deleted {} events and {} snapshots", deleted, pictures);
  }
  return deleted;
}

}  // namespace actiond::service
