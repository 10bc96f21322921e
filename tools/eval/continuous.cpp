// actiond-eval continuous: action segments and frame labels on scenes with per-frame truth.
//   actiond-eval continuous --scene FILE.rgbd [--scene ...] [--model MODEL] [--variant 'K=V;K=V' ...]
// Every scene goes through the pipeline once; every variant's recogniser runs on what it sees.
//
// Predicted segments come from the recogniser's events, true ones from the per-frame truth
// labels; they are matched one to one, greedily, when they belong to the same person, have the
// same action and overlap with temporal IoU >= 0.5. With the detector, a track belongs to the
// truth person whose instance id most of its detection pixels carried, frame by frame, over the
// track's life (ClipPerson::truth); a track never on a person belongs to nobody (all its
// segments are false positives).
#include "actiond/app/clip_runner.hpp"
#include "actiond/app/config.hpp"
#include "actiond/app/model_locator.hpp"
#include "actiond/core/annotation.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/recognition/action_recognizer.hpp"
#include "common/subcommands.hpp"
#include "eval/common.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace actiond;
using actiond::tools::eval::split;

struct Segment {
  uint32_t person;
  std::string action;
  double start, end, emitted = 0;
  int frames = 0, seen = 0;  // truth: frames, and frames with the person in view
  bool in_view() const { return 2 * seen >= frames; }
};

double iou(const Segment& a, const Segment& b) {
  double inter = std::max(0.0, std::min(a.end, b.end) - std::max(a.start, b.start));
  double uni = std::max(a.end, b.end) - std::min(a.start, b.start);
  return uni > 0 ? inter / uni : 0;
}

struct ContinuousScore {
  int tp = 0, n_pred = 0, n_true = 0;
  std::vector<double> delays;
  std::map<std::string, std::array<int, 3>> per_action;  // matched, predicted, true
  long frames = 0, frames_right = 0;                     // frame labels against the truth

  double precision() const { return n_pred ? double(tp) / n_pred : 0; }
  double recall() const { return n_true ? double(tp) / n_true : 0; }
  static double f1_of(double p, double r) { return p + r > 0 ? 2 * p * r / (p + r) : 0; }
  double f1() const { return f1_of(precision(), recall()); }
  double frame_accuracy() const { return frames ? double(frames_right) / double(frames) : 0; }
  double mean_delay() const {
    double sum = 0;
    for (double d : delays) sum += d;
    return delays.empty() ? 0 : sum / double(delays.size());
  }
  void print(const std::string& name) const {
    std::printf("%s%ssegments: %d true, %d predicted, %d matched (IoU >= 0.5, same person and action)\n",
                name.c_str(), name.empty() ? "" : ": ", n_true, n_pred, tp);
    std::printf("segment precision %.3f  recall %.3f  F1 %.3f  mean delay to action_started %.2f s  frame accuracy %.3f\n",
                precision(), recall(), f1(), mean_delay(), frame_accuracy());
    for (const auto& [a, v] : per_action) {
      const double p = v[1] ? double(v[0]) / v[1] : 0, r = v[2] ? double(v[0]) / v[2] : 0;
      std::printf("  %-14s matched %3d, predicted %3d, true %3d  P %.2f R %.2f F1 %.2f\n", a.c_str(), v[0], v[1], v[2],
                  p, r, f1_of(p, r));
    }
  }
  nlohmann::json json(const std::string& name) const {
    nlohmann::json j;
    j["name"] = name;
    j["segment_precision"] = precision(), j["segment_recall"] = recall(), j["segment_f1"] = f1();
    j["mean_delay_s"] = mean_delay(), j["frame_accuracy"] = frame_accuracy();
    j["true_segments"] = n_true, j["predicted_segments"] = n_pred, j["matched"] = tp;
    for (const auto& [a, v] : per_action) j["per_action"][a] = {{"matched", v[0]}, {"predicted", v[1]}, {"true", v[2]}};
    return j;
  }
};

// One recogniser setting scored on the same pipeline run as the others (--variant).
struct ContinuousVariant {
  std::string name;
  app::Config config;
  std::shared_ptr<const recognition::ActionModel> model;
  ContinuousScore score, in_view;  // all true segments; only those whose person is in view
};

// "KEY=VALUE;KEY=VALUE" on top of the config and --set; the key "model" names the model file.
ContinuousVariant make_variant(const std::string& spec, const app::Config& base, const std::vector<std::string>& sets,
                               const std::string& default_model) {
  ContinuousVariant v{spec, base, nullptr, {}, {}};
  app::OptionTable table = app::make_option_table(v.config);
  for (const auto& s : sets) table.load_override(s);
  std::string model_path = default_model;
  for (const auto& kv : split(spec, ';')) {
    if (kv.starts_with("model=")) model_path = kv.substr(6);
    else table.load_override(kv);
  }
  // No --model: the config's model, or the shipped default, found as the daemon finds it.
  if (model_path.empty()) model_path = app::locate_model(v.config.general.model);
  if (model_path.empty()) throw InputError("continuous: no model given (--model) and none shipped");
  auto model = std::make_shared<recognition::ActionModel>(recognition::ActionModel::load(model_path));
  model->check_fits(v.config.recognition, model_path);
  v.model = std::move(model);
  return v;
}

// The true segments of each person: runs of the same label in the frame truth. A person is in
// view on a frame when at least 0.5 % of the image shows them with a depth reading (400 pixels
// at 320 x 240): a person beyond the sensor's range (5 m in the synthetic sensor) is in the
// image but not in the depth, and no depth-based pipeline can see them.
void add_truth(double t, const Annotation& truth, const DepthImage* depth, std::map<uint32_t, std::vector<Segment>>& segs) {
  std::map<uint32_t, size_t> pixels;
  const bool with_depth = depth && depth->data.size() == truth.instance.size();
  for (size_t i = 0; i < truth.instance.size(); ++i)
    if (truth.instance[i] && (!with_depth || depth->data[i] != 0)) ++pixels[truth.instance[i]];
  for (const auto& pt : truth.people) {
    auto& s = segs[pt.id];
    if (pt.action.empty()) continue;
    if (!(!s.empty() && s.back().action == pt.action && t - s.back().end < 0.2)) s.push_back({pt.id, pt.action, t, t});
    s.back().end = t, ++s.back().frames;
    s.back().seen += pixels[pt.id] >= truth.instance.size() / 200;
  }
}

std::vector<Segment> predicted_segments(const std::vector<recognition::ActionEvent>& events, double last_t,
                                        const std::map<uint32_t, uint32_t>& person_of) {
  std::vector<Segment> pred;
  std::map<uint32_t, size_t> open;
  for (const auto& e : events) {
    if (e.type == "action_started") {
      auto it = person_of.find(e.track);
      open[e.track] = pred.size();
      pred.push_back({it == person_of.end() ? 0u : it->second, e.action, e.start_t, last_t, e.t});
    } else if (open.count(e.track)) {
      pred[open[e.track]].end = e.start_t + e.duration;
      open.erase(e.track);
    }
  }
  return pred;
}

// `in_view_only`: true segments whose person is out of view on most of their frames are not
// scored, and a prediction matched to one counts neither way.
void score_scene(const std::vector<Segment>& truth, const std::vector<Segment>& pred, const recognition::ActionModel& model,
                 ContinuousScore& sc, bool in_view_only, bool print) {
  // Only actions the model knows can be found; the rest are reported, not scored.
  std::vector<bool> used(pred.size(), false), ignored(pred.size(), false);
  for (const auto& t : truth) {
    if (model.class_index(t.action) < 0) continue;
    const bool scored = !in_view_only || t.in_view();
    if (scored) ++sc.n_true, sc.per_action[t.action][2]++;
    int best = -1;
    double best_iou = 0.5;
    for (size_t k = 0; k < pred.size(); ++k)
      if (!used[k] && pred[k].person == t.person && pred[k].action == t.action && iou(pred[k], t) >= best_iou)
        best = int(k), best_iou = iou(pred[k], t);
    if (best >= 0 && !scored) {
      used[size_t(best)] = ignored[size_t(best)] = true;
    } else if (best >= 0) {
      used[size_t(best)] = true, ++sc.tp, sc.per_action[t.action][0]++;
      sc.delays.push_back(pred[size_t(best)].emitted - t.start);
    }
  }
  for (size_t k = 0; k < pred.size(); ++k)
    if (!ignored[k]) ++sc.n_pred, sc.per_action[pred[k].action][1]++;
  if (!print) return;
  // Per person: the true segments, then the predicted ones ('*' = matched one).
  std::map<uint32_t, std::vector<std::string>> lines;
  char buf[160];
  for (const auto& t : truth) {
    std::snprintf(buf, sizeof buf, "  true %-14s %6.2f - %6.2f s%s", t.action.c_str(), t.start, t.end,
                  t.in_view() ? "" : " (out of view)");
    lines[t.person].push_back(buf);
  }
  for (size_t k = 0; k < pred.size(); ++k) {
    std::snprintf(buf, sizeof buf, "  pred %-14s %6.2f - %6.2f s (event at %.2f)%s", pred[k].action.c_str(),
                  pred[k].start, pred[k].end, pred[k].emitted, used[k] ? " *" : "");
    lines[pred[k].person].push_back(buf);
  }
  for (const auto& [person, ls] : lines) {
    std::printf("person %u:\n", person);
    for (const auto& l : ls) std::printf("%s\n", l.c_str());
  }
}

// Runs the pipeline once per scene and every variant's recogniser on what it sees.
void run_continuous(const std::vector<std::string>& scenes, std::vector<ContinuousVariant>& vars,
                    const app::Config& config, const app::ClipOptions& options, bool print_segments,
                    const std::string& frames_path) {
  std::ofstream frames_csv;
  if (!frames_path.empty()) {
    frames_csv.open(frames_path);
    if (!frames_csv) throw InputError(frames_path + ": cannot write");
    frames_csv << "scene,t,track,person,truth,classifier,label,confidence,action,speed_kmh,cue\n";
  }
  for (const auto& scene : scenes) {
    std::vector<recognition::ActionRecognizer> recs;
    for (const auto& v : vars) recs.emplace_back(v.config.recognition, v.model);
    std::vector<std::vector<recognition::ActionEvent>> events(vars.size());
    std::map<uint32_t, std::vector<Segment>> truth;
    std::map<uint32_t, std::map<uint32_t, int>> votes;  // track -> truth person -> frames
    std::vector<recognition::TrackInput> in;
    double last_t = 0;
    app::run_clip(scene, config, options, [&](const app::ClipFrame& f) {
      in.clear();
      for (const auto& p : f.people) {
        in.push_back({p.track, p.centroid, p.box, p.flow});
        if (p.truth) votes[p.track][p.truth]++;
      }
      std::map<uint32_t, std::string> truth_action;  // this frame's truth per person
      if (f.truth) {
        add_truth(f.t, *f.truth, f.depth, truth);
        for (const auto& pt : f.truth->people) truth_action[pt.id] = pt.action;
      }
      for (size_t v = 0; v < vars.size(); ++v) {
        recs[v].update(f.t, in, events[v]);
        for (const auto& p : f.people)
          for (const auto& st : recs[v].status())
            if (st.track == p.track && !st.frame_label.empty() && p.truth && truth_action.count(p.truth)) {
              ++vars[v].score.frames;
              vars[v].score.frames_right += st.frame_label == truth_action[p.truth];
            }
        if (v == 0 && frames_csv.is_open())
          for (const auto& p : f.people)
            if (const auto* st = recs[v].status_of(p.track))
              frames_csv << scene << ',' << f.t << ',' << p.track << ',' << p.truth << ','
                         << (truth_action.count(p.truth) ? truth_action[p.truth] : "") << ',' << st->classifier_label << ','
                         << st->frame_label << ',' << st->frame_confidence << ',' << st->action << ',' << st->speed_kmh << ','
                         << st->cue_label << '\n';
      }
      last_t = f.t;
    });
    std::map<uint32_t, uint32_t> person_of;
    for (const auto& [track, vs] : votes) {
      int best = 0;
      for (auto [person, n] : vs)
        if (n > best) best = n, person_of[track] = person;
    }
    std::vector<Segment> all_truth;
    for (auto& [id, segs] : truth)
      for (auto& s : segs) all_truth.push_back(s);
    for (size_t v = 0; v < vars.size(); ++v) {
      recs[v].finish(last_t, events[v]);
      auto pred = predicted_segments(events[v], last_t, person_of);
      if (print_segments) std::printf("%s, %s:\n", scene.c_str(), vars[v].name.empty() ? "default" : vars[v].name.c_str());
      score_scene(all_truth, pred, *vars[v].model, vars[v].score, false, print_segments);
      score_scene(all_truth, pred, *vars[v].model, vars[v].in_view, true, false);
      if (v == 0)
        std::printf("%s: %zu true segments, %zu predicted, %zu tracks (%zu on a person)\n", scene.c_str(),
                    all_truth.size(), pred.size(), votes.size(), person_of.size());
    }
  }
  for (const auto& v : vars) {
    v.score.print(v.name);
    std::printf("  in view only (true segments whose person is in view on most frames): P %.3f R %.3f F1 %.3f (%d true)\n",
                v.in_view.precision(), v.in_view.recall(), v.in_view.f1(), v.in_view.n_true);
  }
}

// The command line.
struct ContinuousArgs {
  std::vector<std::string> scenes, variants, sets;
  std::string model_path, config_path, json_path, frames_path, level = "warn";
  app::ClipOptions options;
  bool print_segments = false;
};

void add_continuous_options(CLI::App& app, ContinuousArgs& o) {
  app.add_option("--scene", o.scenes, "FILE.rgbd: a scene with per-frame truth (repeatable)")->required();
  app.add_option("--model", o.model_path,
                 "the model (default: the config's model, else the shipped default, as the daemon finds it)");
  app.add_option("--variant", o.variants,
                 "'K=V;K=V': also score this recogniser setting on the same run (repeatable; key model=FILE names "
                 "another model)");
  actiond::tools::eval::add_config_options(app, o.config_path, o.sets);
  app.add_flag("--masks", o.options.use_masks,
               "people from the instance masks (without it, tracks are matched to truth people by the instance ids "
               "under their detections)");
  app.add_flag("--print-segments", o.print_segments, "list the true and predicted segments per person");
  app.add_option("--frames", o.frames_path, "write the first variant's per-frame labels per track as CSV");
  app.add_option("--json", o.json_path, "write the figures as JSON");
  app.add_option("--log-level", o.level, "(default warn)");
}

int eval_continuous(const ContinuousArgs& o) {
  log::set_level(o.level);
  const app::Config config = actiond::tools::eval::configure(o.config_path, o.sets);
  nlohmann::json report;
  report["protocol"] = "continuous";
  report["masks"] = o.options.use_masks;

  std::vector<ContinuousVariant> vars;
  std::vector<std::string> variants = o.variants;
  if (variants.empty()) variants.push_back("");
  for (const auto& v : variants) vars.push_back(make_variant(v, config, o.sets, o.model_path));
  run_continuous(o.scenes, vars, config, o.options, o.print_segments, o.frames_path);
  report["segment_precision"] = vars[0].score.precision(), report["segment_recall"] = vars[0].score.recall();
  report["segment_f1"] = vars[0].score.f1(), report["accuracy"] = vars[0].score.f1();
  report["mean_delay_s"] = vars[0].score.mean_delay();
  report["true_segments"] = vars[0].score.n_true, report["predicted_segments"] = vars[0].score.n_pred;
  report["matched"] = vars[0].score.tp;
  report["frame_accuracy"] = vars[0].score.frame_accuracy();
  auto& arr = report["variants"] = nlohmann::json::array();
  for (const auto& v : vars) {
    arr.push_back(v.score.json(v.name));
    arr.back()["in_view"] = v.in_view.json(v.name);
  }
  report["in_view"] = vars[0].in_view.json(vars[0].name);
  if (!o.json_path.empty()) actiond::tools::eval::write_json(o.json_path, report);
  return 0;
}

actiond::tools::Register reg("continuous", "action segments and frame labels on scenes with per-frame truth",
                             actiond::tools::options_then(add_continuous_options, eval_continuous));

}  // namespace
