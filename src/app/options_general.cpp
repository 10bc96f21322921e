#include "actiond/app/config.hpp"

namespace actiond::app {

void bind_general_options(OptionTable& t, GeneralParams& p, io::SourceOptions& s) {
  t.section("", "General");
  t.add("name", p.name,
        "this camera's name, in every event, topic and metric: [a-z0-9_-], at most 64 (\"\" = the host name)");
  t.add("input", p.input, "frame source URI: openni://[SERIAL|Dummy], FILE.oni, FILE.rgbd, FILE.pcd, tum:DIR, seq:DIR, synth:k=v,...");
  t.add("log_level", p.log_level, "log level", {"trace", "debug", "info", "warn", "error", "off"});
  t.add("log_format", p.log_format,
        "stderr lines: text (time, level), or journal (a <priority> prefix journald reads, for journalctl -p); auto = journal when stderr is the journal (JOURNAL_STREAM)",
        {"auto", "text", "journal"});
  t.add("model", p.model, "action model file, or the name of a shipped model; empty = the default scenes-dmm.model; \"none\" = no model, the global cues only (the daemon refuses to start when the model is not found)");
  t.section("source", "Frame source");
  t.add("paced", s.paced, "recordings: deliver frames at their recorded rate (false = as fast as possible)");
  t.add("loop", s.loop, "recordings: start again at the end");
  t.add("drop_when_behind", s.drop_when_behind,
        "paced recordings: drop (and count) frames the pipeline is not ready for, as a live camera does");
  t.add("width", s.width, 160, 1920, "live cameras: requested width in pixels");
  t.add("height", s.height, 120, 1080, "live cameras: requested height in pixels");
  t.add("fps", s.fps, 1, 120, "live cameras: requested frames per second");
  t.add("stall_timeout_s", s.stall_timeout_s, 0.1, 60.0, "live cameras: seconds without a frame before the camera is reopened");
}

}  // namespace actiond::app
