// actiond-eval falls: fall detection on synthetic scenes with per-frame truth (`actiond-synth scene
// --falls RATE`, and `--actions fallfree` for a day without falls).
//   actiond-eval falls --scene FILE.rgbd [--scene ...] [--masks] [--config FILE] [--model FILE]
//                      [--set KEY=VALUE ...] [--json OUT.json] [--print-events]
// Every scene goes through the daemon's pipeline (app::Pipeline: detector or masks, tracker,
// recogniser with the default model unless --model, the person_down rule) and its events are
// matched to the true falls:
//   a true fall is a run of `falling` frames of one person; it is down at the run's end (the
//   first frame of the `lying` that follows) and its episode lasts until that person's `rising`
//   ends. It is in view when that person covers >= 0.5 % of the image with depth on at least half
//   of the frames from the fall's start to person_down_s after it is down; it is counted when it is
//   in view and lies at least person_down_s + 1 s (the recording does not end on it).
//   It is detected by a `falling` segment when an action_started of `falling` on one of that
//   person's tracks is emitted between the fall's start and 2 s after it is down, and by
//   person_down when a person_down of one of its tracks is emitted between the fall's start and
//   1 s after its lying ends. Recall counts either (and each on its own).
//   A false fall is an action_started of `falling` or a person_down outside every true fall's
//   episode of that person; per hour of recording and per person-hour.
//   person_down delay: emission time minus the time the person is down, for falls in view that
//   lie at least person_down_s + 2 s (the goal: person_down_s +- 2 s).
// Tracks belong to the truth person whose instance id most of their detection pixels carried
// over their life (with --masks a track is the instance id).
#include "actiond/app/config.hpp"
#include "actiond/app/model_locator.hpp"
#include "actiond/app/option_table.hpp"
#include "actiond/app/pipeline.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/io/source_uri.hpp"
#include "actiond/service/event.hpp"
#include "common/subcommands.hpp"
#include "eval/common.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace {

using namespace actiond;
using nlohmann::json;

constexpr double kFallingTolerance = 2.0;  // s after the person is down: a `falling` segment may start until then
constexpr double kDownAfterLying = 1.0;    // s after the lying ends: person_down may come until then
constexpr double kInViewShare = 0.005;     // of the image's pixels, with depth

struct TrueFall {
  uint32_t person = 0;
  double start = 0, down = 0, lying_end = 0, episode_end = 0;
  long frames = 0, visible_frames = 0;  // from start to down + person_down_s
  std::string direction, from;           // from the manifest, when it says
  bool in_view() const { return frames > 0 && visible_frames * 2 >= frames; }
  // Counted: in view, and lying long enough for person_down to be possible (a fall the recording
  // ends on within person_down_s + 1 s of the person being down is left out, and reported).
  bool counted(double down_s) const { return in_view() && lying_end - down >= down_s + 1.0; }
  bool by_falling = false, by_down = false;
  double down_delay = NAN;  // person_down emission - down
};

struct Emitted {
  service::EventType type;
  uint64_t track;
  std::string action;
  double t;      // stream time of the frame that emitted it
  double start;  // stream time of its start_time
};

struct SceneResult {
  std::string path;
  double seconds = 0;
  int people = 0;
  std::vector<TrueFall> falls;
  std::vector<Emitted> false_falls;
  long falling_events = 0, down_events = 0;
};

// The fall variants the manifest records (scene entry, person, start_frame -> direction, from).
std::map<std::pair<uint32_t, long>, std::pair<std::string, std::string>> manifest_falls(const std::string& scene) {
  std::map<std::pair<uint32_t, long>, std::pair<std::string, std::string>> out;
  namespace fs = std::filesystem;
  const fs::path file(scene);
  const fs::path m = file.parent_path() / "manifest.json";
  std::ifstream in(m);
  if (!in) return out;
  const json j = json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.contains("clips")) return out;
  for (const auto& c : j["clips"]) {
    if (c.value("path", "") != file.filename().string() || !c.contains("people")) continue;
    for (const auto& [id, segs] : c["people"].items())
      for (const auto& s : segs)
        if (s.value("action", "") == "falling" && s.contains("fall"))
          out[{uint32_t(std::stoul(id)), s.value("start_frame", 0L)}] = {s["fall"].value("direction", ""),
                                                                           s["fall"].value("from", "")};
  }
  return out;
}

// What one scene's frames show: per truth person the label runs (falling, lying, rising) and
// visibility; per track the truth ids under its detections; the fall events emitted.
struct SceneTruth {
  struct Run {
    std::string label;
    double start = 0;
    long start_frame = 0;
  };
  std::map<uint32_t, Run> current;
  std::map<uint32_t, std::vector<std::pair<Run, double>>> runs;  // closed runs and their end time
  std::map<uint32_t, std::vector<std::pair<double, bool>>> visible;  // per frame: time, in view
  std::map<uint64_t, std::map<uint32_t, long>> votes;                // track -> truth id -> pixels
  std::vector<Emitted> emitted;
  std::set<uint32_t> people;
  std::vector<uint32_t> pixels;  // scratch
  std::map<uint32_t, long> count;
};

// One frame after the pipeline has processed it, at stream time t.
void observe_frame(const Frame& frame, const app::Pipeline& pipeline, double t, bool masks, bool print, SceneTruth& s) {
  // Truth: labels and pixels with depth per person.
  s.count.clear();
  const auto& inst = frame.truth.instance;
  for (size_t i = 0; i < inst.size(); ++i)
    if (inst[i] && frame.depth.data[i]) ++s.count[inst[i]];
  for (const auto& p : frame.truth.people) {
    s.people.insert(p.id);
    auto it = s.current.find(p.id);
    if (it == s.current.end() || it->second.label != p.action) {
      if (it != s.current.end()) s.runs[p.id].push_back({it->second, t});
      s.current[p.id] = SceneTruth::Run{p.action, t, long(frame.index)};
    }
    s.visible[p.id].push_back({t, double(s.count[p.id]) >= kInViewShare * double(inst.size())});
  }
  // Tracks to truth people.
  for (const auto& p : pipeline.people()) {
    if (masks) {
      s.votes[p.track][p.track] += 1;
      continue;
    }
    s.pixels.clear();
    pipeline.detection_pixels(p.track, s.pixels);
    for (uint32_t px : s.pixels)
      if (px < inst.size() && inst[px]) ++s.votes[p.track][inst[px]];
  }
  for (const auto& e : pipeline.events()) {
    const bool fall = e.type == service::EventType::action_started && e.action == "falling";
    const bool down = e.type == service::EventType::person_down || e.type == service::EventType::person_up;
    if (!fall && !down) continue;
    s.emitted.push_back({e.type, e.track, e.action, t, e.start_time});
    if (print)
      std::printf("event %s track %llu %s t=%.2f start=%.2f\n", service::to_string(e.type), (unsigned long long)e.track,
                  e.action.c_str(), t, e.start_time);
  }
}

// Each track's truth person: the one most of its pixels showed (0: nobody).
std::map<uint64_t, uint32_t> track_owners(const SceneTruth& s) {
  std::map<uint64_t, uint32_t> owner;
  for (const auto& [track, v] : s.votes) {
    uint32_t best = 0;
    long most = 0;
    for (const auto& [id, n] : v)
      if (n > most) most = n, best = id;
    owner[track] = best;
  }
  return owner;
}

// The true falls: every `falling` run, with the lying and rising that follow it.
std::vector<TrueFall> true_falls(SceneTruth& s, const std::string& path, double down_s) {
  const auto variants = manifest_falls(path);
  std::vector<TrueFall> falls;
  for (const auto& [id, list] : s.runs)
    for (size_t i = 0; i < list.size(); ++i) {
      if (list[i].first.label != "falling") continue;
      TrueFall f;
      f.person = id;
      f.start = list[i].first.start;
      f.down = list[i].second;
      f.lying_end = f.down;
      f.episode_end = f.down;
      if (i + 1 < list.size() && list[i + 1].first.label == "lying") f.lying_end = f.episode_end = list[i + 1].second;
      if (i + 2 < list.size() && list[i + 2].first.label == "rising") f.episode_end = list[i + 2].second;
      for (const auto& [tv, vis] : s.visible[id])
        if (tv >= f.start && tv <= f.down + down_s) ++f.frames, f.visible_frames += vis;
      if (auto v = variants.find({id, list[i].first.start_frame}); v != variants.end())
        f.direction = v->second.first, f.from = v->second.second;
      falls.push_back(f);
    }
  return falls;
}

// The emitted events against the true falls: detections, and false falls.
void match_events(const SceneTruth& s, SceneResult& r) {
  std::map<uint64_t, uint32_t> owner = track_owners(s);
  for (const auto& e : s.emitted) {
    if (e.type == service::EventType::person_up) continue;
    const bool is_down = e.type == service::EventType::person_down;
    (is_down ? r.down_events : r.falling_events)++;
    const uint32_t who = owner.count(e.track) ? owner[e.track] : 0;
    bool in_episode = false;
    for (TrueFall& f : r.falls) {
      if (f.person != who || e.t < f.start || e.t > f.episode_end + kDownAfterLying) continue;
      in_episode = true;
      if (!is_down && e.t <= f.down + kFallingTolerance) f.by_falling = true;
      if (is_down && e.t <= f.lying_end + kDownAfterLying && !f.by_down) f.by_down = true, f.down_delay = e.t - f.down;
    }
    if (!in_episode) r.false_falls.push_back(e);
  }
}

SceneResult run_scene(const std::string& path, const app::Config& config,
                      const std::shared_ptr<const recognition::ActionModel>& model, bool masks, bool print) {
  SceneResult r;
  r.path = path;
  auto source = io::open_source(io::parse_source_uri(path), {});
  const auto k = source->intrinsics();
  app::PipelineOptions po;
  po.use_masks = masks;
  app::Pipeline pipeline(config, k, model, 0.0, po);
  SceneTruth s;
  Frame frame;
  double t = 0, t0 = -1;
  for (;;) {
    const auto st = source->next(frame);
    if (st == io::ReadStatus::End) break;
    if (st != io::ReadStatus::Frame) throw InputError(path + ": " + source->error());
    pipeline.process(frame);
    if (t0 < 0) t0 = frame.seconds();
    t = pipeline.stream_time();
    observe_frame(frame, pipeline, t, masks, print, s);
  }
  pipeline.finish();
  for (auto& [id, run] : s.current) s.runs[id].push_back({run, t});
  r.seconds = t;
  r.people = int(s.people.size());
  r.falls = true_falls(s, path, config.recognition.person_down.seconds);
  match_events(s, r);
  return r;
}

// The command line.
struct FallEvalArgs {
  std::vector<std::string> scenes, sets;
  std::string config_path, model_path, json_path;
  bool masks = false, print = false;
};

void add_fall_eval_options(CLI::App& cli, FallEvalArgs& o) {
  cli.add_option("--scene", o.scenes,
                 "a scene with per-frame truth (actiond-synth scene --falls RATE; repeatable)")
      ->required();
  cli.add_flag("--masks", o.masks, "take people from the instance masks instead of the detector");
  cli.add_option("--config", o.config_path, "config file (default: the built-in defaults)");
  cli.add_option("--model", o.model_path, "the model (default: the daemon's, located as the daemon does)");
  cli.add_option("--set", o.sets, "KEY=VALUE: override one config key (repeatable)");
  cli.add_option("--json", o.json_path, "also write the figures as JSON");
  cli.add_flag("--print-events", o.print, "print the falling, person_down and person_up events as they come");
}


// The sums over the scenes.
struct FallTotals {
  long falls = 0, in_view = 0, by_either = 0, by_falling = 0, by_down = 0, false_n = 0, delays_n = 0, delays_ok = 0,
       delays_seen = 0;
  double hours = 0, person_hours = 0, delay_sum = 0, delay_worst = 0;
  std::map<std::string, std::pair<long, long>> per_variant;  // "direction from" -> in view, detected
};

// One scene's row (printed), added to the totals; returns the scene's JSON.
json tally_scene(const std::string& path, const SceneResult& r, double down_s, FallTotals& tot) {
  long iv = 0, e = 0, fa = 0, dn = 0;
  json jf = json::array();
  for (const auto& f : r.falls) {
    jf.push_back({{"person", f.person}, {"start", f.start}, {"down", f.down}, {"lying_end", f.lying_end},
                  {"in_view", f.in_view()}, {"counted", f.counted(down_s)}, {"direction", f.direction}, {"from", f.from},
                  {"by_falling", f.by_falling}, {"by_person_down", f.by_down},
                  {"person_down_delay", std::isnan(f.down_delay) ? json(nullptr) : json(f.down_delay)}});
    if (!f.counted(down_s)) continue;
    ++iv;
    e += f.by_falling || f.by_down, fa += f.by_falling, dn += f.by_down;
    auto& pv = tot.per_variant[f.direction + " from " + f.from];
    ++pv.first, pv.second += f.by_falling || f.by_down;
    if (f.lying_end - f.down >= down_s + 2) {
      ++tot.delays_n;
      if (!std::isnan(f.down_delay)) {
        ++tot.delays_seen;
        tot.delay_sum += f.down_delay;
        tot.delay_worst = std::max(tot.delay_worst, std::abs(f.down_delay - down_s));
        tot.delays_ok += std::abs(f.down_delay - down_s) <= 2.0;
      }
    }
  }
  json jfalse = json::array();
  for (const auto& x : r.false_falls) jfalse.push_back({{"type", service::to_string(x.type)}, {"track", x.track}, {"t", x.t}});
  std::printf("%-28s %7.1f %6zu %7ld %7ld %7ld %7ld %6zu\n", std::filesystem::path(path).filename().c_str(),
              r.seconds / 60, r.falls.size(), iv, e, fa, dn, r.false_falls.size());
  for (const auto& x : r.false_falls)
    std::printf("  false: %s track %llu at %.1f s\n", service::to_string(x.type), (unsigned long long)x.track, x.t);
  tot.falls += long(r.falls.size()), tot.in_view += iv, tot.by_either += e, tot.by_falling += fa, tot.by_down += dn;
  tot.false_n += long(r.false_falls.size());
  tot.hours += r.seconds / 3600, tot.person_hours += r.seconds * r.people / 3600;
  return {{"path", path}, {"seconds", r.seconds}, {"people", r.people}, {"falls", jf}, {"false_falls", jfalse},
          {"falling_events", r.falling_events}, {"person_down_events", r.down_events}};
}

double ratio(long a, long b) { return b ? double(a) / double(b) : 0.0; }

// The totals, printed; returns them as the JSON's summary.
json summarise(const FallTotals& t, double down_s) {
  std::printf("falls %ld (counted: in view, lying >= person_down_s + 1 s: %ld): recall %.3f (falling segment %.3f, person_down %.3f)\n", t.falls, t.in_view,
              ratio(t.by_either, t.in_view), ratio(t.by_falling, t.in_view), ratio(t.by_down, t.in_view));
  std::printf("false falls %ld in %.2f h of recording (%.2f person-hours): %.2f per hour, %.2f per person-hour\n",
              t.false_n, t.hours, t.person_hours, t.hours > 0 ? t.false_n / t.hours : 0.0,
              t.person_hours > 0 ? t.false_n / t.person_hours : 0.0);
  std::printf("person_down delay after down, falls lying >= %.0f s: %ld of %ld within %.0f +- 2 s, mean %.2f s, "
              "worst |delay - %.0f| %.2f s\n",
              down_s + 2, t.delays_ok, t.delays_n, down_s, t.delays_seen ? t.delay_sum / double(t.delays_seen) : 0.0,
              down_s, t.delay_worst);
  for (const auto& [v, n] : t.per_variant) std::printf("  %-26s %ld of %ld\n", v.c_str(), n.second, n.first);
  return {{"falls", t.falls},
          {"counted", t.in_view},
          {"recall", ratio(t.by_either, t.in_view)},
          {"recall_falling", ratio(t.by_falling, t.in_view)},
          {"recall_person_down", ratio(t.by_down, t.in_view)},
          {"false_falls", t.false_n},
          {"hours", t.hours},
          {"person_hours", t.person_hours},
          {"false_per_hour", t.hours > 0 ? t.false_n / t.hours : 0.0},
          {"false_per_person_hour", t.person_hours > 0 ? t.false_n / t.person_hours : 0.0},
          {"person_down_timed", t.delays_n},
          {"person_down_within_2s", t.delays_ok},
          {"person_down_mean_delay_s", t.delays_seen ? t.delay_sum / double(t.delays_seen) : 0.0},
          {"person_down_worst_error_s", t.delay_worst}};
}

int eval_falls(const FallEvalArgs& args) {
  const std::string& model_path = args.model_path;
  const bool masks = args.masks;
  log::set_level("warn");
  const app::Config config = actiond::tools::eval::configure(args.config_path, args.sets);
  // The daemon's model unless told otherwise (as the daemon locates it).
  const auto located = app::load_located_model(model_path.empty() ? config.general.model : model_path, config.recognition);

  json out = {{"masks", masks}, {"model", located.path}, {"person_down_s", config.recognition.person_down.seconds},
              {"scenes", json::array()}};
  const double down_s = config.recognition.person_down.seconds;
  std::printf("%-28s %7s %6s %7s %7s %7s %7s %6s\n", "scene", "min", "falls", "counted", "either", "falling", "down",
              "false");
  FallTotals totals;
  for (const auto& path : args.scenes) {
    const SceneResult r = run_scene(path, config, located.model, masks, args.print);
    out["scenes"].push_back(tally_scene(path, r, down_s, totals));
  }
  out["summary"] = summarise(totals, down_s);
  if (!args.json_path.empty()) actiond::tools::eval::write_json(args.json_path, out);
  return 0;
}

actiond::tools::Register reg("falls", "fall detection on synthetic scenes with per-frame truth",
                             actiond::tools::options_then(add_fall_eval_options, eval_falls));

}  // namespace
