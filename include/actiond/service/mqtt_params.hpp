#pragma once
// Parameters of the MQTT client ([mqtt] in the config file, bound in src/app/options_mqtt.cpp;
// the defaults here are the shipped defaults). docs/mqtt.md describes topics and guarantees.
#include <string>
#include <vector>

namespace actiond::service {

struct MqttParams {
  bool enabled = false;
  std::string host = "127.0.0.1";
  int port = 1883;  // 8883 is the usual TLS port
  // TLS is on when ca_file is set: the broker's certificate is verified against it, and its host
  // name against `host`. cert_file + key_file: a client certificate, for brokers that ask for one.
  std::string tls_ca_file;
  std::string tls_cert_file;
  std::string tls_key_file;
  std::string username;       // "" = no user name
  std::string password_file;  // file holding the password; must not be world-readable
  std::string client_id;      // "" = actiond-<name>
  std::string topic_prefix = "actiond";
  int qos = 1;           // of every message: 1 = at least once (0 = at most once)
  int keepalive_s = 30;  // ping period; the broker publishes the will after 1.5 periods of silence
  // Limits, so that a broker that is away or slow costs bounded memory.
  int max_inflight = 100;         // events handed to the broker and not yet acknowledged
  int queue_max = 100000;         // events waiting in the store at most; the oldest are skipped beyond
  double tracks_max_hz = 5.0;     // the retained tracks message at most this often
  double reconnect_min_s = 1.0;   // first retry after a lost or refused connection; doubles
  double reconnect_max_s = 30.0;  // cap of the retry delay
  // Home Assistant MQTT discovery: a device per camera, a sensor per action count, a binary sensor
  // per alert action.
  bool home_assistant = false;
  std::string discovery_prefix = "homeassistant";
  std::vector<std::string> alert_actions = {"person_down"};
};

}  // namespace actiond::service
