#include "actiond/core/clock.hpp"
#include "actiond/core/log.hpp"
#include "server_impl.hpp"

#include <event2/event.h>

#include <algorithm>
#include <iterator>
#include <mutex>

// The server's commit path: publish() queues an event in the inbox; the loop
// commits the inbox to the store in batches (one transaction each), and only
// then broadcasts the batch and queues its webhooks. A failed commit keeps its
// events to retry; retention keeps the store bounded.
namespace actiond::service {

// Opens the store: what earlier runs left in it, then retention.
void Server::Impl::open_store() {
  store = std::make_unique<EventStore>(resolve_store_path(p),
                                       p.store_sync == "full");
  if (p.store_max_mb > 0)
    store->set_max_bytes(int64_t(p.store_max_mb * 1024 * 1024));
  next_id = store->next_id();
  previous.max_track = store->max_track();
  previous.last_event_time = store->last_event_time();
  previous.open = store->open_events();
  apply_retention();
}

void Server::Impl::apply_retention() {
  retention_deleted +=
      store->apply_retention(wall_seconds(), p.retention_days * 86400.0,
                             int64_t(p.retention_max_mb) * 1024 * 1024);
  store_events = store->count();
}

uint64_t Server::publish(Event event) {
  Impl &s = *impl_;
  uint64_t id;
  bool was_empty;
  {
    std::lock_guard lock(s.mu);
    if (!s.accepting || s.inbox.size() >= Impl::inbox_max) {
      ++s.refused;
      return 0;
    }
    id = event.id = s.next_id++;
    was_empty = s.inbox.empty();
    s.inbox.push_back(std::move(event));
  }
  ++s.published;
  if (was_empty)
    event_active(s.wake, 0, 0);
  return id;
}

// Events per round of process_inbox(): one round's frames take at most ~1/4 of
// a client's send buffer (an event frame is ~200 bytes), so a client that keeps
// up is never judged slow because a burst was queued faster than the loop could
// write it.
size_t Server::Impl::round_events() const {
  return std::clamp<size_t>(size_t(std::max(0, p.ws_send_buffer_bytes)) / 1024,
                            16, 1024);
}

// The next batch to commit: a failed commit is retried before anything newer
// (the inbox stays bounded); a full store retries its oldest half alone, since
// a batch larger than the room left would never fit.
std::vector<Event> Server::Impl::next_batch() {
  std::vector<Event> batch;
  std::lock_guard lock(mu);
  if (!uncommitted.empty()) {
    const size_t n = store_state == "full"
                         ? std::max<size_t>(1, uncommitted.size() / 2)
                         : uncommitted.size();
    batch.assign(std::make_move_iterator(uncommitted.begin()),
                 std::make_move_iterator(uncommitted.begin() + ptrdiff_t(n)));
    uncommitted.erase(uncommitted.begin(), uncommitted.begin() + ptrdiff_t(n));
  } else {
    const size_t n = std::min(inbox.size(), round_events());
    batch.assign(std::make_move_iterator(inbox.begin()),
                 std::make_move_iterator(inbox.begin() + ptrdiff_t(n)));
    inbox.erase(inbox.begin(), inbox.begin() + ptrdiff_t(n));
  }
  return batch;
}

// Commits up to round_events() events in one transaction, then publishes them;
// re-arms the wake-up when more are waiting, so that sockets are served between
// rounds. `all`: rounds until the inbox is empty (stopping).
void Server::Impl::process_inbox(bool all) {
  if (!store)
    return;
  bool more = true;
  while (more) {
    std::vector<Event> batch = next_batch();
    if (batch.empty())
      return;
    const double now = wall_seconds();
    std::vector<WebhookDelivery> deliveries = webhooks->select(batch, now);
    try {
      store->commit(batch, deliveries); // committed before anyone hears of them
    } catch (const std::exception &e) {
      store_failed(e.what(), batch);
      std::lock_guard lock(mu);
      uncommitted.insert(uncommitted.begin(),
                         std::make_move_iterator(batch.begin()),
                         std::make_move_iterator(batch.end()));
      return;
    }
    if (store_state != "ok") {
      log::get("service")->info(
          "event store: commits succeed again ({} failed meanwhile)",
          store_failures.load());
      store_state = "ok";
      store_error.clear();
    }
    committed += batch.size();
    store_events += batch.size();
    for (const Event &e : batch) {
      ++events_by_type[size_t(e.type)];
      broadcast(e);
    }
    webhooks->enqueue(deliveries, now);
    {
      std::lock_guard lock(mu);
      more = !inbox.empty();
    }
    if (more && !all) {
      event_active(wake, 0, 0);
      return;
    }
  }
}

// A failed commit: the state /health reports, a log line at most every 30 s,
// and on a full store (the disk, or service.store.max_mb) room is made at once
// for `waiting`, the events that failed: their pictures are given up (retention
// gives up the stored ones first too), and retention runs down to 90 % of the
// hard limit less what they need.
void Server::Impl::store_failed(const std::string &what,
                                std::vector<Event> &waiting) {
  ++store_failures;
  const bool full = what.find("full") != std::string::npos;
  store_state = full ? "full" : "failing";
  store_error = what;
  const double now = mono_s();
  if (now - last_store_log >= 30.0) {
    log::get("service")->error("event store: commit of {} events failed ({} "
                               "failures in all), retrying every second: {}",
                               waiting.size(), store_failures.load(), what);
    last_store_log = now;
  }
  if (!full)
    return;
  size_t pictures = 0;
  for (Event &e : waiting)
    if (!e.snapshot_png.empty())
      std::string().swap(e.snapshot_png), ++pictures;
  if (pictures)
    log::get("service")->warn(
        "event store full: {} waiting events keep no snapshot", pictures);
  if (now - last_full_retention < 5.0)
    return;
  last_full_retention = now;
  try {
    int64_t limit = int64_t(p.retention_max_mb) * 1024 * 1024;
    if (p.store_max_mb > 0) {
      const int64_t hard = int64_t(p.store_max_mb * 1024 * 1024);
      const int64_t room = std::max<int64_t>(
          hard / 10, hard * 9 / 10 - 2048 * int64_t(waiting.size()));
      limit = limit > 0 ? std::min(limit, room) : room;
    }
    retention_deleted += store->apply_retention(
        wall_seconds(), p.retention_days * 86400.0, limit);
    store_events = store->count();
  } catch (const std::exception &e) {
    log::get("service")->debug(
        "event store: retention on a full store failed: {}", e.what());
  }
}

} // namespace actiond::service
