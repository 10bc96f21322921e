#include "actiond/app/config.hpp"

namespace actiond::app {

void bind_mqtt_options(OptionTable& t, service::MqttParams& p) {
  t.section("mqtt",
            "MQTT client (libmosquitto, a thread of its own): events, tracks, action counts, availability");
  t.add("enabled", p.enabled, "publish to the broker below");
  t.add("host", p.host, "broker host name or address");
  t.add("port", p.port, 1, 65535, "broker port (usually 1883, 8883 with TLS)");
  t.add("username", p.username, "user name (\"\" = none)");
  t.add("password_file", p.password_file,
        "file holding the password (\"\" = none); must not be world-readable");
  t.add("client_id", p.client_id, "MQTT client id (\"\" = actiond-<name>)");
  t.add("topic_prefix", p.topic_prefix,
        "topics are <topic_prefix>/<name>/{events,tracks,availability,actions/<action>}");
  t.add("qos", p.qos, 0, 1, "of every message: 1 = at least once, resent until the broker acknowledges");
  t.add("keepalive_s", p.keepalive_s, 5, 3600,
        "ping period; the broker publishes the will (offline) after 1.5 of them");
  t.add("max_inflight", p.max_inflight, 1, 65000, "events sent and not yet acknowledged, at most");
  t.add("queue_max", p.queue_max, 1, 100000000,
        "events waiting for the broker at most (in the store); the oldest are skipped beyond");
  t.add("tracks_max_hz", p.tracks_max_hz, 0.1, 30.0, "the retained tracks message at most this often");
  t.add("reconnect_min_s", p.reconnect_min_s, 0.1, 3600.0,
        "first retry after a lost or refused connection; doubles");
  t.add("reconnect_max_s", p.reconnect_max_s, 0.1, 86400.0, "cap of the retry delay");
  t.add("home_assistant", p.home_assistant, "publish Home Assistant MQTT discovery (a device per camera)");
  t.add("discovery_prefix", p.discovery_prefix, "Home Assistant's discovery prefix");
  t.add("alert_actions", p.alert_actions,
        "actions that get a Home Assistant binary sensor (on while anyone does it)");
  t.section(
      "mqtt.tls",
      "TLS to the broker: on when ca_file is set (the broker's certificate and host name are verified)");
  t.add("ca_file", p.tls_ca_file, "CA certificates (PEM) that signed the broker's certificate");
  t.add("cert_file", p.tls_cert_file, "client certificate (PEM), for brokers that require one");
  t.add("key_file", p.tls_key_file, "its private key (PEM)");
}

}  // namespace actiond::app
