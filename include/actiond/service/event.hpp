#pragma once
// What the service publishes and serves: events, track snapshots and the daemon's status. Plain
// structs filled by the app from the pipeline; the service never sees the algorithms' objects.
#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <iterator>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace actiond::service {

// person_down: a person has lain on the floor for recognition.person_down_s seconds (an alert;
// start_time is when they went down). person_up: that person is up again or their track ended
// (start_time the same, end_time when it was over).
enum class EventType { track_new, track_lost, action_started, action_ended, person_down, person_up };
inline constexpr EventType kEventTypes[] = {EventType::track_new,      EventType::track_lost,  EventType::action_started,
                                            EventType::action_ended,   EventType::person_down, EventType::person_up};
inline constexpr size_t kEventTypeCount = std::size(kEventTypes);
const char* to_string(EventType t);
// Throws InputError naming the text when it is not one of the names.
EventType event_type_from_string(const std::string& s);

// Whether events of this type keep a snapshot: action_started and every alert type (anything but
// the start and end of a track and the end of an action), so a new alert type gets one too.
inline bool keeps_snapshot(EventType t) {
  return t != EventType::track_new && t != EventType::track_lost && t != EventType::action_ended &&
         t != EventType::person_up;
}

// One per-person event (the shape of Frigate's new/end events). The same object goes to the
// store, the WebSocket stream and the webhooks.
struct Event {
  uint64_t id = 0;  // assigned by Server::publish(): unique and increasing across restarts
  EventType type = EventType::action_started;
  uint64_t track = 0;    // person (track) id
  std::string action;    // action name ("" for track_new / track_lost)
  double confidence = 0; // 0..1
  double start_time = 0; // Unix seconds: when the track appeared / the action started
  std::optional<double> end_time;  // Unix seconds: track_lost / action_ended / person_up only
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // metres (ground frame when known)
  // A small picture of the moment (PNG; keeps_snapshot() types): the publisher sets the bytes,
  // the store keeps them beside the event (GET /api/v1/events/{id}/snapshot.png) and deletes
  // them with it. Events read back from the store have has_snapshot set and no bytes.
  std::string snapshot_png;
  bool has_snapshot = false;
  // "" normally; "restart": an action_ended / track_lost that the next start published for a run
  // that was killed with the action or track open (end_time = that run's last event). In the JSON
  // of the stream, the webhooks and stdout; not kept in the store.
  std::string reason;

  // The moment the event happened: end_time when known, else start_time (what ?since= filters).
  double time() const { return end_time ? *end_time : start_time; }
  // end_time - start_time, or nullopt when the event has no end.
  std::optional<double> duration() const {
    return end_time ? std::optional<double>(*end_time - start_time) : std::nullopt;
  }
  bool operator==(const Event&) const = default;
};

// A person tracked now (GET /tracks, GET /actions).
struct TrackSnapshot {
  uint64_t id = 0;
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // centroid, metres
  Eigen::Vector3f velocity = Eigen::Vector3f::Zero();  // m/s
  Eigen::Vector3f box_min = Eigen::Vector3f::Zero();   // axis-aligned bounding box, metres
  Eigen::Vector3f box_max = Eigen::Vector3f::Zero();
  std::string action;     // current action ("" = none yet)
  double confidence = 0;  // of the current action
  double since = 0;       // Unix seconds: when the current action started
  double first_seen = 0;  // Unix seconds: when the track appeared
};

// The MQTT publisher's counters, for /metrics, /health and tests (a copy, taken on any thread).
struct MqttCounters {
  bool connected = false;         // a session with the broker now (CONNACK accepted)
  uint64_t connects = 0;          // sessions begun
  uint64_t connect_failures = 0;  // attempts that failed (refused, unreachable, TLS, auth)
  uint64_t events_sent = 0;       // event messages handed to the broker (resends by libmosquitto apart)
  uint64_t events_acked = 0;      // acknowledged by the broker
  uint64_t events_skipped = 0;    // dropped because more than queue_max waited
  uint64_t state_messages = 0;    // tracks, action counts, availability, discovery
  uint64_t cursor = 0;            // the last event acknowledged, in order
  uint64_t queued = 0;            // events announced by notify() and not yet acknowledged
  double disconnected_s = 0;      // seconds without a session (since start or since it was lost)
};

// What /health and /metrics report about the rest of the daemon.
struct StatusSnapshot {
  std::string camera_state = "starting";  // e.g. "connected", "disconnected", "playing", "ended"
  bool camera_ok = false;                 // false makes /health answer 503
  std::string source;                     // input URI (credentials stripped by the app)
  std::string model;                      // model name or file
  double fps = 0;                         // frames processed per second, recent average
  uint64_t frames = 0;                    // frames processed since start
  uint64_t dropped_frames = 0;            // dropped because the pipeline fell behind
  int people = 0;                         // tracks now
  // Per pipeline stage, seconds per frame (recent mean), e.g. {"perception", 0.004}.
  std::vector<std::pair<std::string, double>> stage_latency_s;
  // Per stage, every frame's seconds as a histogram: counts[i] frames took <= bounds[i] (not
  // cumulative; the last count is above every bound), their sum and number.
  struct Histogram {
    std::vector<double> bounds;
    std::vector<uint64_t> counts;
    double sum = 0;
    uint64_t count = 0;
  };
  std::vector<std::pair<std::string, Histogram>> stage_histograms;
  double last_frame_age_s = -1;  // seconds since the last frame arrived (-1 = none yet)
  // The floor the detector found (not the configured mounting alone).
  bool floor_found = false;
  double camera_height_m = 0;  // above the floor
  double camera_tilt_deg = 0;  // pitched down
  std::optional<MqttCounters> mqtt;  // the publisher's, when [mqtt] is enabled
};

}  // namespace actiond::service
