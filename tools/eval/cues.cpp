// actiond-eval cues: frame accuracy per class of the global-cues recogniser (thesis chapter 4) on
// labelled clips, e.g. `actiond-synth dataset --actions globalcues`.
//   actiond-eval cues --manifest DATA/manifest.json [--masks] [--every N] [--config FILE] [--json FILE] [--trace ACTION]
// Every clip goes through the real pipeline (app::run_clip: detection, tracking; --masks takes the
// person from the instance ids); per frame, the clip's truth person's track feeds a GlobalCues and
// its reported label is compared with the frame's truth label, mapped to the rule it should give:
// standing, walking, jogging, running, crouching, standing_up as they are; sitting_down -> the
// seated rule ("sitting", the thesis's sitting-down rule reads the box proportions). --every N
// feeds only every Nth frame (30 fps becomes 30 / N: the thresholds are per second, thesis 4.3).
// Frames before the velocity is known (the first back_seconds of a track) have no label; they
// are counted as "none" and reported, not dropped.
#include "actiond/app/clip_runner.hpp"
#include "actiond/app/config.hpp"
#include "actiond/core/error.hpp"
#include "actiond/recognition/global_cues.hpp"
#include "actiond/recognition/manifest.hpp"
#include "common/subcommands.hpp"
#include "eval/common.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace {

using namespace actiond;

// The rule label a frame with this truth action should get ("" = the cues have no rule for it).
std::string expected_cue(const std::string& action) {
  static const std::set<std::string> same{"standing", "walking", "jogging", "running", "crouching", "standing_up"};
  if (same.count(action)) return action;
  if (action == "sitting_down") return "sitting";
  return "";
}

struct Counts {
  std::map<std::string, std::map<std::string, long>> confusion;  // expected -> reported -> frames
};

void run(const std::string& manifest, bool masks, int every, const std::string& trace, const app::Config& config, Counts& counts,
         long& clips_used, long& clips_skipped) {
  for (const auto& clip : recognition::read_manifest(manifest)) {
    const std::string expected = expected_cue(clip.action);
    if (expected.empty()) {
      ++clips_skipped;
      continue;
    }
    ++clips_used;
    std::map<uint32_t, std::unique_ptr<recognition::GlobalCues>> cues;  // per track
    size_t n = 0;
    app::ClipOptions options;
    options.use_masks = masks;
    app::run_clip(clip.path, config, options, [&](const app::ClipFrame& f) {
      if (n++ % size_t(every) != 0) return;
      // The clip's truth label this frame (the clip's action when the frame carries none).
      std::string truth = clip.action;
      if (f.truth)
        for (const auto& p : f.truth->people)
          if (!p.action.empty()) truth = p.action;
      const std::string want = expected_cue(truth);
      if (want.empty()) return;
      std::string got = "none (missed)";
      for (const auto& p : f.people) {
        auto& g = cues[p.track];
        if (!g) g = std::make_unique<recognition::GlobalCues>(config.recognition.global_cues);
        const std::string& label = g->update(f.t, p.centroid, p.box);
        if (!trace.empty() && clip.action == trace)
          std::printf("trace %s %zu t=%.2f box=%.2f,%.2f,%.2f kmh=%.2f vz=%.2f raw=%s label=%s\n", clip.path.c_str(), n, f.t,
                      p.box.x(), p.box.y(), p.box.z(), g->speed_kmh(), g->velocity().z(), g->rule_label().c_str(), label.c_str());
        // The truth person: with masks the track is the instance id; with the detector, the
        // detection that mostly covers an instance.
        if (p.truth != 0 || masks) got = label.empty() ? "none (no velocity yet)" : label;
      }
      ++counts.confusion[want][got];
    });
  }
}

// The command line.
struct CuesEvalArgs {
  std::string manifest, config_path, json_path, trace;
  bool masks = false;
  int every = 1;
};

void add_cues_eval_options(CLI::App& app, CuesEvalArgs& o) {
  app.add_option("--manifest", o.manifest, "labelled clips, e.g. actiond-synth dataset --actions globalcues")
      ->required();
  app.add_flag("--masks", o.masks, "people from the instance masks instead of the detector");
  app.add_option("--every", o.every, "feed every Nth frame (30 fps becomes 30 / N)")->check(CLI::Range(1, 30));
  app.add_option("--config", o.config_path, "a daemon config file");
  app.add_option("--json", o.json_path, "write the figures as JSON");
  app.add_option("--trace", o.trace, "one line per frame of that action's clips: box, speed, rule, label");
}

int eval_cues(const CuesEvalArgs& o) {
  const std::string &manifest = o.manifest, &config_path = o.config_path, &json_path = o.json_path, &trace = o.trace;
  const bool masks = o.masks;
  const int every = o.every;
  app::Config config;
  if (!config_path.empty()) config = app::load_config(config_path);

  Counts counts;
  long used = 0, skipped = 0;
  run(manifest, masks, every, trace, config, counts, used, skipped);

  std::set<std::string> reported;
  for (const auto& [want, row] : counts.confusion)
    for (const auto& [got, n] : row) reported.insert(got);
  std::printf("global cues, frame accuracy per class: %ld clips (%ld without a rule skipped), %s, every %d frame(s)\n",
              used, skipped, masks ? "people from masks" : "people from the detector", every);
  std::printf("%-14s %8s %9s   reported labels (frames)\n", "truth -> rule", "frames", "accuracy");
  nlohmann::json out = {{"manifest", manifest}, {"masks", masks}, {"every", every}, {"classes", nlohmann::json::object()}};
  long all = 0, all_right = 0;
  for (const auto& [want, row] : counts.confusion) {
    long total = 0;
    for (const auto& [got, n] : row) total += n;
    const long right = row.count(want) ? row.at(want) : 0;
    all += total, all_right += right;
    std::printf("%-14s %8ld %8.1f %%  ", want.c_str(), total, 100.0 * double(right) / double(total));
    for (const auto& [got, n] : row) std::printf(" %s %ld", got.c_str(), n);
    std::printf("\n");
    out["classes"][want] = {{"frames", total}, {"accuracy", double(right) / double(total)}, {"reported", row}};
  }
  const double acc = all ? double(all_right) / double(all) : 0;
  std::printf("all %ld frames: %.1f %%\n", all, 100 * acc);
  out["accuracy"] = acc;
  out["frames"] = all;
  if (!json_path.empty()) actiond::tools::eval::write_json(json_path, out);
  return 0;
}

actiond::tools::Register reg("cues", "frame accuracy per class of the global-cues recogniser (thesis chapter 4)",
                             actiond::tools::options_then(add_cues_eval_options, eval_cues));

}  // namespace
