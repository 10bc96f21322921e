#pragma once
// The daemon's run: the capture thread, the pipeline thread, and either the service (REST,
// WebSocket, webhooks, store) or headless JSON lines on stdout.
#include "actiond/app/config.hpp"

#include <string>
#include <vector>

namespace actiond::recognition {
class ActionModel;
}

namespace actiond::app {

struct RunOptions {
  std::string config_path;      // "" = compiled-in defaults (reloaded on SIGHUP when set)
  // Command-line overrides of the file, applied at start and again on every SIGHUP reload:
  // --set SECTION.KEY=VALUE (in order), then --input, --model and --log-level when given.
  std::vector<std::string> overrides;
  std::string input, model, log_level;
  bool headless = false;        // no sockets: JSON lines on stdout
  bool print_frames = false;    // headless: a `frame` line per frame
  bool fast = false;            // recordings: do not pace at the recorded rate
  bool exit_at_end = false;     // not headless: exit when a recording ends
  bool use_masks = false;       // people from instance masks (recordings with ground truth)
};

// The configuration of a run: the file (or the compiled-in defaults), then the overrides. A bad
// file or override is an InputError naming it.
Config effective_config(const RunOptions& options);

// Runs until the input ends (headless / --exit-at-end) or SIGTERM/SIGINT; returns the exit code.
int run_daemon(Config config, const RunOptions& options);
// Every check the daemon makes at start, without opening the camera or binding: the model (loads,
// fits the config), the input URI (parses; synth: its options; a file: it exists), the service
// (token file, listen address, webhooks) and the webhooks' actions against the model's classes.
// The problems found, each naming what is wrong; empty = the daemon would start.
std::vector<std::string> check_startup(const Config& config);
// The action names events can carry: the model's classes, or the global cues' labels without one.
std::vector<std::string> action_names(const Config& config, const recognition::ActionModel* model);
// Throws InputError naming a webhook whose `actions` has a name that is not in `names`.
void check_webhook_actions(const service::ServiceParams& p, const std::vector<std::string>& names);

// Asks a running run_daemon() to stop, as SIGTERM does (for tests that run it on a thread).
void request_daemon_stop();

}  // namespace actiond::app
