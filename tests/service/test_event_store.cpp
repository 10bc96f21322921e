#include "actiond/core/error.hpp"
#include "actiond/service/event_store.hpp"
#include "test_support.hpp"

#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <set>

using namespace actiond;
using namespace actiond::service;

namespace {
Event make_event(uint64_t id, EventType type, uint64_t track, const std::string& action, double t) {
  Event e;
  e.id = id;
  e.type = type;
  e.track = track;
  e.action = action;
  e.confidence = 0.5 + 0.01 * double(id % 50);
  e.start_time = t;
  if (type == EventType::action_ended || type == EventType::track_lost) e.end_time = t + 2.0;
  e.position = {float(id), 1.5f, -0.25f};
  return e;
}
}  // namespace

TEST_CASE("events round-trip and queries filter, order and paginate") {
  auto dir = test::scratch_dir("store_query");
  EventStore s((dir / "events.db").string());
  CHECK(s.next_id() == 1);
  std::vector<Event> batch;
  for (uint64_t i = 1; i <= 30; ++i)
    batch.push_back(make_event(i, i % 2 ? EventType::action_started : EventType::action_ended, i % 3,
                               i % 5 == 0 ? "pointing" : "walking", 1000.0 + double(i)));
  s.commit(batch, {});
  CHECK(s.count() == 30);
  CHECK(s.next_id() == 31);
  CHECK(s.get(7).value() == batch[6]);
  CHECK_FALSE(s.get(99).has_value());

  EventQuery q;
  q.limit = 10;
  auto page1 = s.query(q);  // newest first
  REQUIRE(page1.size() == 10);
  CHECK(page1.front().id == 30);
  CHECK(page1.back().id == 21);
  q.cursor = page1.back().id;
  auto page2 = s.query(q);
  REQUIRE(page2.size() == 10);
  CHECK(page2.front().id == 20);

  EventQuery asc;
  asc.newest_first = false;
  asc.limit = 3;
  asc.cursor = 5;
  auto a = s.query(asc);
  REQUIRE(a.size() == 3);
  CHECK(a[0].id == 6);

  EventQuery f;
  f.actions = {"pointing"};
  f.track = 0;  // ids 15, 30
  auto p = s.query(f);
  REQUIRE(p.size() == 2);
  CHECK(p[0].id == 30);
  CHECK(p[1].id == 15);

  // time() is the end for ended events: even ids end at 1000 + id + 2, odd ids start at 1000 + id.
  EventQuery t;
  t.since = 1011.5;
  t.until = 1013.5;
  std::set<uint64_t> ids;
  for (auto& e : s.query(t)) ids.insert(e.id);
  CHECK(ids == std::set<uint64_t>{10, 13});  // 10 ended at 1012, 13 started at 1013; 11 at 1011, 12 at 1014
}

TEST_CASE("ids stay unique after the newest events were deleted and the store reopened") {
  auto dir = test::scratch_dir("store_ids");
  const std::string path = (dir / "events.db").string();
  {
    EventStore s(path);
    s.commit({make_event(1, EventType::track_new, 1, "", 10), make_event(2, EventType::track_new, 2, "", 20)}, {});
    CHECK(s.apply_retention(1e9, 1.0, 0) == 2);  // everything is ancient
    CHECK(s.count() == 0);
  }
  EventStore s(path);
  CHECK(s.next_id() == 3);
}

TEST_CASE("retention deletes by age and by size") {
  auto dir = test::scratch_dir("store_retention");
  EventStore s((dir / "events.db").string());
  std::vector<Event> batch;
  for (uint64_t i = 1; i <= 5000; ++i) batch.push_back(make_event(i, EventType::action_started, i, "walking", double(i)));
  s.commit(batch, {});
  // By age: at now = 6000 with 30 days... use a 2000 s window: keeps time >= 4000.
  CHECK(s.apply_retention(6000.0, 2000.0, 0) == 3999);
  CHECK(s.count() == 1001);
  CHECK(s.query({}).front().id == 5000);
  // By size: refill, then cap at a quarter of what it holds.
  batch.clear();
  for (uint64_t i = 5001; i <= 20000; ++i) batch.push_back(make_event(i, EventType::action_started, i, "walking", double(i)));
  s.commit(batch, {});
  const int64_t full = s.size_bytes();
  const size_t before = s.count();
  s.apply_retention(0.0, 0.0, full / 4);
  CHECK(s.size_bytes() <= full / 4);
  CHECK(s.count() < before / 3);
  CHECK(s.count() > 0);
  EventQuery oldest;
  oldest.newest_first = false;
  oldest.limit = 1;
  CHECK(s.query(oldest).front().id > 5000);  // the oldest went first
  CHECK(s.query({}).front().id == 20000);    // the newest stayed
}

TEST_CASE("over its size limit, the store gives up pictures, then events nobody waits for, then the rest") {
  auto dir = test::scratch_dir("store_retention_order");
  EventStore s((dir / "events.db").string());
  std::vector<Event> batch;
  std::vector<WebhookDelivery> waiting;
  for (uint64_t i = 1; i <= 3000; ++i) {
    batch.push_back(make_event(i, EventType::action_started, i, "walking", double(i)));
    if (i % 10 == 0) batch.back().snapshot_png = std::string(2000, 'p');
    if (i <= 200) waiting.push_back({"hook", i, 1, 0.0});  // the oldest 200: their receiver is away
  }
  s.commit(batch, waiting);
  const int64_t full = s.size_bytes();
  // A limit the events alone fit in: only pictures go.
  s.apply_retention(0.0, 0.0, full * 2 / 3);
  CHECK(s.count() == 3000);
  CHECK_FALSE(s.snapshot(10).has_value());
  // Tighter: events go, oldest first, but not the ones a webhook still waits for.
  s.apply_retention(0.0, 0.0, full / 5);
  CHECK(s.size_bytes() <= full / 5);
  CHECK(s.count() < 3000);
  CHECK(s.get(1).has_value());
  CHECK(s.get(200).has_value());
  CHECK_FALSE(s.get(201).has_value());
  CHECK(s.get(3000).has_value());
  CHECK(s.pending_deliveries().size() == 200);
  // Too small even for what waits: the oldest go anyway (and are logged).
  s.apply_retention(0.0, 0.0, full / 100);
  CHECK_FALSE(s.get(1).has_value());
  CHECK(s.pending_deliveries().size() < 200);
}

TEST_CASE("the webhook queue lives in the store and follows its events") {
  auto dir = test::scratch_dir("store_queue");
  const std::string path = (dir / "events.db").string();
  {
    EventStore s(path);
    s.commit({make_event(1, EventType::action_started, 1, "a", 10), make_event(2, EventType::action_started, 1, "a", 11)},
             {{"hook", 1, 0, 10.0}, {"hook", 2, 0, 11.0}, {"old", 2, 0, 11.0}});
    s.update_delivery({"hook", 1, 3, 99.0});
  }
  EventStore s(path);
  auto pending = s.pending_deliveries();
  REQUIRE(pending.size() == 3);
  CHECK(pending[0].event_id == 1);
  CHECK(pending[0].attempts == 3);
  CHECK(pending[0].next_attempt == 99.0);
  CHECK(s.remove_deliveries_except({"hook"}) == 1);
  s.remove_delivery("hook", 1);
  CHECK(s.pending_deliveries().size() == 1);
  s.apply_retention(1e9, 1.0, 0);  // deleting the event deletes its delivery
  CHECK(s.pending_deliveries().empty());
}

TEST_CASE("an event's snapshot is stored with it, flagged on every read, and deleted with it by retention") {
  auto dir = test::scratch_dir("store_snapshots");
  EventStore s((dir / "events.db").string());
  Event with = make_event(1, EventType::action_started, 4, "pointing", 1000.0);
  with.snapshot_png = std::string("\x89PNG\r\n\x1a\n", 8) + std::string(3000, '\0');
  const Event without = make_event(2, EventType::action_ended, 4, "pointing", 5000.0);
  s.commit({with, without}, {});
  const auto events = s.query({});
  REQUIRE(events.size() == 2);
  CHECK(events[1].has_snapshot);  // oldest last
  CHECK(events[1].snapshot_png.empty());  // queries never load the pictures
  CHECK_FALSE(events[0].has_snapshot);
  CHECK(s.get(1)->has_snapshot);
  REQUIRE(s.snapshot(1).has_value());
  CHECK(*s.snapshot(1) == with.snapshot_png);
  CHECK_FALSE(s.snapshot(2).has_value());
  CHECK(s.apply_retention(5000.0, 100.0, 0) == 1);  // event 1 is too old
  CHECK_FALSE(s.snapshot(1).has_value());
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open((dir / "events.db").c_str(), &db) == SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(db, "SELECT COUNT(*) FROM event_snapshots", -1, &st, nullptr);
  REQUIRE(sqlite3_step(st) == SQLITE_ROW);
  CHECK(sqlite3_column_int(st, 0) == 0);  // no orphaned picture left behind
  sqlite3_finalize(st);
  sqlite3_close(db);
}

TEST_CASE("a store from a newer actiond, or a file that is not a store, is refused with a message") {
  auto dir = test::scratch_dir("store_version");
  const std::string path = (dir / "events.db").string();
  { EventStore s(path); }
  sqlite3* db;
  REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
  sqlite3_exec(db, "PRAGMA user_version = 99", nullptr, nullptr, nullptr);
  sqlite3_close(db);
  CHECK_THROWS_WITH_AS(EventStore{path}, doctest::Contains("newer actiond"), InputError);
  const std::string junk = (dir / "junk.db").string();
  FILE* f = std::fopen(junk.c_str(), "wb");
  std::fputs("this is not an SQLite database, just some text that is long enough to have a header...", f);
  std::fclose(f);
  CHECK_THROWS_WITH_AS(EventStore{junk}, doctest::Contains("junk.db"), InputError);
}

TEST_CASE("every committed event survives kill -9 of the writing process") {
  auto dir = test::scratch_dir("store_kill9");
  const std::string path = (dir / "events.db").string();
  int pipefd[2];
  REQUIRE(::pipe(pipefd) == 0);
  pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    // The child commits small batches as fast as it can and reports each committed id.
    ::close(pipefd[0]);
    try {
      EventStore s(path);
      for (uint64_t id = 1;; id += 3) {
        s.commit({make_event(id, EventType::action_started, 1, "walking", double(id)),
                  make_event(id + 1, EventType::action_ended, 1, "walking", double(id)),
                  make_event(id + 2, EventType::track_lost, 1, "", double(id))},
                 {{"hook", id, 0, 0.0}});
        uint64_t last = id + 2;
        if (::write(pipefd[1], &last, sizeof last) != sizeof last) break;
      }
    } catch (...) {
    }
    ::_exit(0);
  }
  ::close(pipefd[1]);
  uint64_t last_reported = 0, v;
  // Let it commit a while, then kill it in the middle of whatever it is doing.
  while (last_reported < 150 && ::read(pipefd[0], &v, sizeof v) == sizeof v) last_reported = v;
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  CHECK(WIFSIGNALED(status));
  while (::read(pipefd[0], &v, sizeof v) == sizeof v) last_reported = v;  // reported just before the kill
  ::close(pipefd[0]);

  EventStore s(path);
  EventQuery q;
  q.newest_first = false;
  q.limit = 100000;
  auto events = s.query(q);
  REQUIRE(events.size() >= last_reported);
  for (uint64_t id = 1; id <= last_reported; ++id) {
    REQUIRE(events[id - 1].id == id);  // every reported id, in order, none missing
  }
  CHECK(events.size() % 3 == 0);  // transactions are all-or-nothing
  CHECK(s.pending_deliveries().size() == events.size() / 3);
  CHECK(s.next_id() == events.size() + 1);
}

TEST_CASE("a version 1 store is migrated: its events, ids and webhook queue kept, person_down accepted") {
  auto dir = test::scratch_dir("store_migrate");
  const std::string path = (dir / "events.db").string();
  sqlite3* db;
  REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
  // The version 1 schema, as actiond wrote it before person_down.
  const char* v1 = R"(
    CREATE TABLE events (id INTEGER PRIMARY KEY AUTOINCREMENT,
      type TEXT NOT NULL CHECK (type IN ('track_new','track_lost','action_started','action_ended')),
      track INTEGER NOT NULL, action TEXT NOT NULL, confidence REAL NOT NULL, start_time REAL NOT NULL,
      end_time REAL, time REAL NOT NULL, x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL, committed REAL NOT NULL);
    CREATE INDEX events_time ON events(time);
    CREATE INDEX events_track ON events(track, id);
    CREATE TABLE webhook_queue (endpoint TEXT NOT NULL,
      event_id INTEGER NOT NULL REFERENCES events(id) ON DELETE CASCADE,
      attempts INTEGER NOT NULL DEFAULT 0, next_attempt REAL NOT NULL, PRIMARY KEY (endpoint, event_id));
    INSERT INTO events VALUES (1, 'track_new', 3, '', 1.0, 10.0, NULL, 10.0, 0, 0, 0, 0);
    INSERT INTO events VALUES (5, 'action_started', 3, 'walking', 0.8, 11.0, NULL, 11.0, 0, 0, 0, 0);
    UPDATE sqlite_sequence SET seq = 9 WHERE name = 'events';
    INSERT INTO webhook_queue VALUES ('hook', 5, 2, 20.0);
    PRAGMA user_version = 1;)";
  REQUIRE(sqlite3_exec(db, v1, nullptr, nullptr, nullptr) == SQLITE_OK);
  sqlite3_close(db);
  {
    EventStore s(path);
    CHECK(s.count() == 2);
    CHECK(s.next_id() == 10);  // ids 6-9 were used once (deleted since): never again
    REQUIRE(s.pending_deliveries().size() == 1);
    CHECK(s.pending_deliveries()[0].event_id == 5);
    CHECK(s.get(5)->action == "walking");
    Event down = make_event(10, EventType::person_down, 3, "lying", 30.0);
    Event up = make_event(11, EventType::person_up, 3, "lying", 30.0);
    up.end_time = 42.0;
    s.commit({down, up}, {{"hook", 10, 0, 30.0}});
    CHECK(s.get(10).value() == down);
    CHECK(s.get(11).value() == up);
    s.apply_retention(1e9, 1.0, 0);  // the queue still follows its events after the rebuild
    CHECK(s.pending_deliveries().empty());
  }
  EventStore again(path);  // and a migrated store opens as it is
  CHECK(again.count() == 0);
  CHECK(again.next_id() == 12);
}
