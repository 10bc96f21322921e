// Ids hold across restarts (issue #24 row 8): track ids continue above the store's, and a killed
// run's open tracks and actions are closed at the next start.
#include "actiond/core/clock.hpp"
#include "actiond/service/event_store.hpp"
#include "daemon_fixture.hpp"

#include <doctest/doctest.h>

using namespace actiond;
using namespace actiond::test;

namespace {
service::Event ev(service::EventType type, uint64_t id, uint64_t track, const std::string& action, double t) {
  service::Event e;
  e.id = id;
  e.type = type;
  e.track = track;
  e.action = action;
  e.confidence = 0.8;
  e.start_time = t;
  if (type == service::EventType::track_lost || type == service::EventType::action_ended) e.end_time = t + 1;
  return e;
}
}  // namespace

TEST_CASE("restart: track ids continue above the store's; the killed run's open track and action are closed") {
  const std::string store_path = (scratch_dir("daemon_restart") / "events.db").string();
  const double t0 = wall_seconds() - 100;
  using T = service::EventType;
  {
    // What a run killed with kill -9 left: track 3 open and walking; track 5 closed; track 7 seen.
    service::EventStore store(store_path);
    store.commit({ev(T::track_new, 1, 3, "", t0), ev(T::action_started, 2, 3, "walking", t0 + 1),
                  ev(T::track_new, 3, 5, "", t0 + 2), ev(T::track_lost, 4, 5, "", t0 + 3),
                  ev(T::track_new, 5, 7, "", t0 + 4), ev(T::track_lost, 6, 7, "", t0 + 9)},
                 {});
  }
  {
    DaemonThread d("synth:people=1,size=320x240,seed=3", "daemon_restart_run", store_path);
    auto h = wait_health(d.port, [](const Health& h) { return camera(h) == "connected"; }, 60);
    REQUIRE(camera(h) == "connected");
    // Until the new run has a track of its own.
    nlohmann::json events;
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(120);  // a sanitizer build is slow
    bool new_track = false;
    while (!new_track && std::chrono::steady_clock::now() < end) {
      events = nlohmann::json::parse(http_get(d.port, "/api/v1/events?order=asc&limit=1000").body, nullptr, false);
      for (auto& e : events["events"]) new_track |= e["id"].get<uint64_t>() > 6 && e["type"] == "track_new";
      if (!new_track) std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    REQUIRE(new_track);
    int closed_track = 0, closed_action = 0;
    for (auto& e : events["events"]) {
      if (e["id"].get<uint64_t>() <= 6) continue;
      if (e["type"] == "track_new") CHECK(e["track"].get<uint64_t>() > 7);  // never 1 again
      if (e["track"].get<uint64_t>() == 3) {
        // Closed where the killed run was last heard of (its newest event), not now.
        CHECK(e["end_time"].get<double>() == doctest::Approx(t0 + 10));
        closed_track += e["type"] == "track_lost";
        closed_action += e["type"] == "action_ended" && e["action"] == "walking";
      }
      CHECK(e["track"].get<uint64_t>() != 5);
    }
    CHECK(closed_track == 1);
    CHECK(closed_action == 1);
  }
  // A second start has nothing left to close.
  service::EventStore store(store_path);
  CHECK(store.open_events().empty());  // the stop closed the new run's own tracks too
}
