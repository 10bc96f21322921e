#pragma once
// The daemon's run: the capture thread, the pipeline thread, and either the service (REST,
// WebSocket, webhooks, store) or headless JSON lines on stdout.
#include "actiond/app/config.hpp"

#include <string>
#include <vector>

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

}  // namespace actiond::app
