#pragma once
// The daemon's whole configuration: one params struct per module, bound to the TOML schema in
// src/app/options_*.cpp. The compiled-in defaults are the shipped config/actiond.toml.
#include "actiond/app/option_table.hpp"
#include "actiond/flow/params.hpp"
#include "actiond/io/source_uri.hpp"
#include "actiond/perception/params.hpp"
#include "actiond/recognition/params.hpp"
#include "actiond/service/mqtt_params.hpp"
#include "actiond/service/params.hpp"
#include "actiond/tracking/params.hpp"

#include <string>

namespace actiond::app {

struct GeneralParams {
  std::string name = "";  // the camera's name; "" = the host name (service::resolve_camera_name)
  std::string input = "openni://";  // the first camera OpenNI2 finds: what an installed box runs
  std::string log_level = "info";
  std::string log_format = "auto";  // auto: journald priority prefixes under systemd (log.hpp)
  std::string model = "";  // "" = the default model shipped with actiond, "none" = no model
};

struct Config {
  GeneralParams general;
  io::SourceOptions source{.paced = true};  // the daemon paces recordings unless --fast
  perception::PerceptionParams perception;
  tracking::TrackingParams tracking;
  flow::FlowParams flow;
  recognition::RecognitionParams recognition;
  service::ServiceParams service;
  service::MqttParams mqtt;
};

// Binders, one per module (each in its own file).
void bind_general_options(OptionTable& t, GeneralParams& p, io::SourceOptions& s);
void bind_perception_options(OptionTable& t, perception::PerceptionParams& p);
void bind_tracking_options(OptionTable& t, tracking::TrackingParams& p);
void bind_flow_options(OptionTable& t, flow::FlowParams& p);
void bind_recognition_options(OptionTable& t, recognition::RecognitionParams& p);
void bind_service_options(OptionTable& t, service::ServiceParams& p);
void bind_mqtt_options(OptionTable& t, service::MqttParams& p);

// The schema bound to `config` (the table holds pointers into it: keep `config` alive).
OptionTable make_option_table(Config& config);
// Defaults, then the file; throws InputError naming file, line and key.
Config load_config(const std::string& path);
// The shipped file's text: the dump of the defaults.
std::string default_config_text();

}  // namespace actiond::app
