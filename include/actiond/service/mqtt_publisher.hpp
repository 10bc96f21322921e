#pragma once
// The MQTT client (libmosquitto): publishes the camera's events, tracks, action counts and
// availability to a broker, and Home Assistant discovery when asked (topics: mqtt_topics.hpp).
//
// It runs on a thread of its own that owns the mosquitto handle, polls its socket beside a wake-up
// eventfd and calls mosquitto_loop_read/write/misc; every libmosquitto callback runs there. A
// thread of its own, not the service's libevent loop, because libmosquitto resolves the broker's
// name, connects and does TLS handshakes with blocking calls, and a broker that is slow or away
// must never stall the REST API, the WebSocket stream or the webhooks.
//
// Nothing is lost while the broker is away: the queue is the event store itself. The publisher
// keeps, per events topic, a cursor in the store (the last event the broker acknowledged) and
// sends the stored events after it in id order, at most max_inflight unacknowledged at a time;
// on reconnect libmosquitto resends the unacknowledged ones first (same order), and after a
// restart everything after the cursor goes out again. QoS 1: a message may arrive twice (the ones
// in flight when a connection or the process died), never out of order for a subscriber of the
// topic, and each carries its event id. The retained topics (tracks, action counts,
// availability, discovery) are current state: they are not queued, they are republished on
// every connect.
//
// Use from the app, after service::Server::start() (the store exists and is migrated):
//   service::MqttPublisher mqtt(params, name, store_path, model_actions);
//   mqtt.start();                        // checks files, opens the store; throws InputError
//   mqtt.notify(id);                     // after Server::publish() returned id (any thread)
//   mqtt.update_tracks(tracks, time);    // the people now (any thread)
//   mqtt.stop();                         // "offline", disconnect, join
#include "actiond/service/event.hpp"
#include "actiond/service/mqtt_params.hpp"
#include "actiond/service/mqtt_topics.hpp"

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace actiond::service {

class MqttPublisher {
 public:
  // `name`: the camera's name (resolved); `store_path`: the event store the service commits to;
  // `actions`: the action names to publish counts for from the start (more are added as seen).
  MqttPublisher(MqttParams params, std::string name, std::string store_path,
                std::vector<std::string> actions = {});
  ~MqttPublisher();  // stop() when still running
  MqttPublisher(const MqttPublisher&) = delete;
  MqttPublisher& operator=(const MqttPublisher&) = delete;

  // Reads the password file (refuses one that the world may read), checks the TLS files, opens the
  // store (its cursor: the first start begins after the newest stored event) and starts the thread,
  // which connects in the background. Throws InputError naming the [mqtt] key on a problem.
  void start();
  // An event with this id was published to the service: send it once it is committed.
  void notify(uint64_t event_id);
  // The people now; published (retained) at most tracks_max_hz, with the action counts.
  void update_tracks(std::vector<TrackSnapshot> tracks, double time);
  // Publishes "offline", waits for the messages in flight until `deadline`, disconnects and joins.
  // Events not yet acknowledged stay queued in the store for the next start. Idempotent.
  void stop(std::chrono::milliseconds deadline = std::chrono::seconds(2));

  MqttCounters counters() const;
  const MqttTopics& topics() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Reads mqtt.password_file: the whole file less a trailing newline; throws InputError when it
// cannot be read, is empty, or when its mode lets others (world) read or write it.
std::string read_mqtt_password_file(const std::string& path);

}  // namespace actiond::service
