// actiond-eval: measures action recognition with the real pipeline on every clip.
//   actiond-eval --manifest M --protocol loao [--descriptors LIST] [--classifiers LIST]
//   actiond-eval --protocol split --manifest TRAIN --test TEST   (or --model MODEL --test TEST)
//   actiond-eval --protocol continuous --scene FILE.rgbd [--scene ...] [--model MODEL]
// Prints the confusion matrix, per-class precision and recall, accuracy and mean precision
// (thesis Tables 6.2-6.4); --json FILE writes them ("accuracy" = the first variant's), --svg FILE
// draws the first variant's confusion matrix.
#include "actiond/app/clip_runner.hpp"
#include "actiond/app/config.hpp"
#include "actiond/app/model_locator.hpp"
#include "actiond/core/annotation.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/recognition/action_recognizer.hpp"
#include "actiond/recognition/confusion_matrix.hpp"
#include "actiond/recognition/manifest.hpp"
#include "actiond/recognition/training.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

using namespace actiond;
using recognition::ClassifierParams;
using recognition::DescriptorParams;

namespace {

void usage() {
  std::puts(
      "usage: actiond-eval --protocol loao|split|continuous [options]\n"
      "  --manifest FILE      data set (loao: all clips; split: training clips)\n"
      "  --test FILE          split: the test data set\n"
      "  --scenes FILE        loao/split: also train (every fold) on the continuous scenes of this manifest\n"
      "  --scene-stride N     with --scenes: frames between scene training windows (actiond-train)\n"
      "  --features FILE      loao/split: clips and scene tracks saved by actiond-train --features-out (repeatable)\n"
      "                       instead of running the pipeline (the config's descriptor only)\n"
      "  --transition         with --scenes: windows over two actions form a transition class (actiond-train)\n"
      "  --model FILE         split: test this model instead of training one; continuous: the model (default: the\n"
      "                       config's model, else the shipped default, as the daemon finds it)\n"
      "  --scene FILE.rgbd    continuous: a scene with per-frame truth (repeatable)\n"
      "  --descriptors LIST   loao/split: descriptor variants FEATURES:NXxNYxNZ[:none][:noocc][:tTHRESHOLD] (FEATURES:\n"
      "                       mean, median, kinematic or dmm; tTHRESHOLD: dmm motion_threshold), with\n"
      "                       @POOLING/LENGTH/SAMPLING a window of its own (e.g. @concat/10/sliding)\n"
      "                       e.g. mean:3x3x4,median:3x3x4,kinematic:2x2x2 (default: the config's)\n"
      "  --fuse W             loao: also score the first and the last result's clip scores fused, (1 - W) first + W last\n"
      "  --classifiers LIST   nn, nn-maha, knn, knn-maha, gmm, gmm-full, lda, crc, svm, kelm; suffix -nopca (default: config's)\n"
      "  --actions A,B,...    only these actions\n"
      "  --config FILE / --set KEY=VALUE   configuration (see actiond-train)\n"
      "  --masks              people from the instance masks\n"
      "  --print-segments     continuous: list the true and predicted segments per person\n"
      "  --frames FILE        continuous: write the first variant's per-frame labels per track as CSV\n"
      "  --variant 'K=V;K=V'  continuous: also score this recogniser setting on the same run (repeatable;\n"
      "                       key model=FILE names another model); without --masks, tracks are matched\n"
      "                       to truth people by the instance ids under their detections\n"
      "  --json FILE          write the figures as JSON\n"
      "  --svg FILE           draw the (first variant's) confusion matrix\n"
      "  --title TEXT         title of the picture\n"
      "  --log-level LEVEL    (default warn)");
}

std::vector<std::string> split(const std::string& s, char sep = ',') {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, sep);)
    if (!x.empty()) out.push_back(x);
  return out;
}

DescriptorParams parse_descriptor(const std::string& spec, DescriptorParams d) {
  auto parts = split(spec, ':');
  if (parts.empty()) throw InputError("--descriptors: empty variant");
  d.features = parse_choice<recognition::Features>(parts[0], "--descriptors " + spec);
  for (size_t i = 1; i < parts.size(); ++i) {
    const std::string& p = parts[i];
    if (const auto facing = parse_enum<recognition::Facing>(p)) d.facing = *facing;
    else if (p == "noocc") d.occupancy = false;
    else if (p == "occ") d.occupancy = true;
    else if (p[0] == 't' && std::sscanf(p.c_str() + 1, "%lf", &d.motion_threshold) == 1) continue;
    else if (std::sscanf(p.c_str(), "%dx%dx%d", &d.nx, &d.ny, &d.nz) != 3 || d.nx < 1 || d.ny < 1 || d.nz < 1)
      throw InputError("--descriptors " + spec + ": expected a grid NXxNYxNZ, none|cloud or noocc, got " + p);
  }
  return d;
}

std::string descriptor_name(const DescriptorParams& d) {
  char threshold[32] = "";
  if (d.motion_threshold > 0) std::snprintf(threshold, sizeof threshold, ":t%g", d.motion_threshold);
  return std::string(enum_name(d.features)) + ":" + std::to_string(d.nx) + "x" + std::to_string(d.ny) + "x" + std::to_string(d.nz) +
         (d.facing == recognition::Facing::none ? ":none" : "") + (d.occupancy ? "" : ":noocc") + threshold;
}

ClassifierParams parse_classifier(const std::string& spec, ClassifierParams c) {
  std::string s = spec;
  if (s.ends_with("-nopca")) c.pca_variance = 0, s = s.substr(0, s.size() - 6);
  if (s == "nn" || s == "knn") c.type = parse_choice<recognition::ClassifierType>(s, "--classifiers"), c.metric = recognition::Metric::euclidean;
  else if (s == "nn-maha" || s == "knn-maha")
    c.type = parse_choice<recognition::ClassifierType>(s.substr(0, s.find('-')), "--classifiers"), c.metric = recognition::Metric::mahalanobis;
  else if (s == "gmm" || s == "gmm-diag") c.type = recognition::ClassifierType::gmm, c.gmm_covariance = recognition::Covariance::diagonal;
  else if (s == "gmm-full") c.type = recognition::ClassifierType::gmm, c.gmm_covariance = recognition::Covariance::full;
  else if (s == "lda") c.type = recognition::ClassifierType::lda;
  else if (s == "crc") c.type = recognition::ClassifierType::crc;
  else if (s == "svm") c.type = recognition::ClassifierType::svm;
  else if (s == "kelm") c.type = recognition::ClassifierType::kelm;
  else throw InputError("--classifiers: unknown classifier " + spec);
  return c;
}

std::string classifier_name(const ClassifierParams& c) {
  std::string n(enum_name(c.type));
  if (c.type != recognition::ClassifierType::gmm && c.metric == recognition::Metric::mahalanobis) n += "-maha";
  if (c.type == recognition::ClassifierType::gmm && c.gmm_covariance == recognition::Covariance::full) n += "-full";
  if (c.type == recognition::ClassifierType::kelm && c.kelm_kernel == recognition::KelmKernel::blocks) n += "-blocks";  // reduces each block itself
  else if (c.pca_variance <= 0) n += "-nopca";
  if (c.test_turns && c.augment_turn_deg != 0) n += "-views";  // also classifies the turned test views
  return n;
}

struct Clip {
  std::string path, action, actor;
  int label = -1;
  std::vector<recognition::FrameDescriptors> variants;  // per descriptor variant
};

// Runs the pipeline over the clips once, computing every descriptor variant per frame.
std::vector<Clip> extract(const std::vector<recognition::ManifestClip>& manifest, const std::vector<std::string>& classes,
                          const std::vector<DescriptorParams>& variants, const app::Config& config,
                          const app::ClipOptions& options) {
  std::vector<Clip> out;
  auto t0 = std::chrono::steady_clock::now();
  size_t done = 0;
  for (const auto& m : manifest) {
    auto it = std::find(classes.begin(), classes.end(), m.action);
    if (it == classes.end()) continue;
    recognition::ClipFeatureCollector collector(variants);
    app::run_clip(m.path, config, options, [&](const app::ClipFrame& f) {
      for (const auto& p : f.people) collector.add(p.track, p.flow);
    });
    Clip c{m.path, m.action, m.actor, int(it - classes.begin()), collector.main_track()};
    if (c.variants[0].empty()) std::fprintf(stderr, "actiond-eval: %s: no person with flow found\n", m.path.c_str());
    out.push_back(std::move(c));
    if (++done % 25 == 0)
      std::fprintf(stderr, "  %zu clips, %.0f s\n", done,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return out;
}

struct Result {
  std::string descriptor, classifier;
  recognition::ConfusionMatrix confusion;
  double seconds = 0;
  std::vector<Eigen::VectorXf> scores;  // loao: per test clip, in a fixed order (for --fuse)
  std::vector<int> truth;
  std::map<std::string, std::pair<int, int>> per_actor;  // loao: correct and tested clips of each left-out actor
};

void print_result(const Result& r, bool full) {
  std::printf("%-28s %-14s accuracy %5.1f %%  mean precision %5.1f %%  (%d clips, %.1f s)\n", r.descriptor.c_str(),
              r.classifier.c_str(), 100 * r.confusion.accuracy(), 100 * r.confusion.mean_precision(),
              r.confusion.total(), r.seconds);
  if (!r.per_actor.empty()) {
    std::printf("  per left-out actor:");
    for (const auto& [actor, n] : r.per_actor) std::printf(" %s %.1f %% (%d)", actor.c_str(), 100.0 * n.first / std::max(1, n.second), n.second);
    std::printf("\n");
  }
  if (full) std::printf("%s\n", r.confusion.text().c_str());
}

// ---- continuous protocol -------------------------------------------------------------------
// Predicted segments come from the recogniser's events, true ones from the per-frame truth
// labels; they are matched one to one, greedily, when they belong to the same person, have the
// same action and overlap with temporal IoU >= 0.5. With the detector, a track belongs to the
// truth person whose instance id most of its detection pixels carried, frame by frame, over the
// track's life (ClipPerson::truth); a track never on a person belongs to nobody (all its
// segments are false positives).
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

int positive_int(const std::string& option, const std::string& v) {
  char* end = nullptr;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end || n < 1 || n > 1000000) throw InputError(option + ": expected a positive integer, got '" + v + "'");
  return int(n);
}

}  // namespace

int main(int argc, char** argv) {
  std::string protocol, manifest, test, model_path, config_path, actions, json_path, svg_path, title, level = "warn";
  std::string descriptors, classifiers;
  std::vector<std::string> sets, scenes, variants;
  std::string train_scenes;
  std::vector<std::string> features_in;
  bool transition = false;
  int scene_stride = 0;
  double fuse = 0;
  app::ClipOptions options;
  bool print_segments = false;
  std::string frames_path;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw InputError(a + ": expected a value");
      return argv[++i];
    };
    try {
      if (a == "--protocol") protocol = next();
      else if (a == "--manifest") manifest = next();
      else if (a == "--test") test = next();
      else if (a == "--model") model_path = next();
      else if (a == "--scene") scenes.push_back(next());
      else if (a == "--variant") variants.push_back(next());
      else if (a == "--scenes") train_scenes = next();
      else if (a == "--features") features_in.push_back(next());
      else if (a == "--transition") transition = true;
      else if (a == "--scene-stride") scene_stride = positive_int(a, next());
      else if (a == "--descriptors") descriptors = next();
      else if (a == "--classifiers") classifiers = next();
      else if (a == "--fuse") {
        const std::string v = next();
        fuse = std::strtod(v.c_str(), nullptr);
        if (!(fuse > 0 && fuse < 1)) throw InputError("--fuse: expected a weight in (0, 1), got '" + v + "'");
      }
      else if (a == "--actions") actions = next();
      else if (a == "--config") config_path = next();
      else if (a == "--set") sets.push_back(next());
      else if (a == "--masks") options.use_masks = true;
      else if (a == "--print-segments") print_segments = true;
      else if (a == "--frames") frames_path = next();
      else if (a == "--json") json_path = next();
      else if (a == "--svg") svg_path = next();
      else if (a == "--title") title = next();
      else if (a == "--log-level") level = next();
      else if (a == "-h" || a == "--help") return usage(), 0;
      else throw InputError("unknown option " + a);
    } catch (const InputError& e) {
      std::fprintf(stderr, "actiond-eval: %s\n", e.what());
      return 2;
    }
  }
  try {
    log::set_level(level);
    app::Config config = config_path.empty() ? app::Config{} : app::load_config(config_path);
    app::OptionTable table = app::make_option_table(config);
    for (const auto& s : sets) table.load_override(s);
    const auto& rp = config.recognition;
    nlohmann::json report;
    report["protocol"] = protocol;
    report["masks"] = options.use_masks;

    if (protocol == "continuous") {
      if (scenes.empty()) throw InputError("continuous: needs at least one --scene");
      std::vector<ContinuousVariant> vars;
      if (variants.empty()) variants.push_back("");
      for (const auto& v : variants) vars.push_back(make_variant(v, config, sets, model_path));
      run_continuous(scenes, vars, config, options, print_segments, frames_path);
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
    } else if (protocol == "loao" || protocol == "split") {
      std::vector<DescriptorParams> dvars;
      std::vector<recognition::WindowParams> dwins;  // per variant: the config's, or the spec's @POOLING/LENGTH/SAMPLING
      for (const auto& s : split(descriptors)) {
        const auto at = s.find('@');
        dvars.push_back(parse_descriptor(s.substr(0, at), rp.descriptor));
        dwins.push_back(rp.window);
        if (at == std::string::npos) continue;
        auto w = split(s.substr(at + 1), '/');
        if (w.size() != 3) throw InputError("--descriptors " + s + ": expected @POOLING/LENGTH/SAMPLING");
        dwins.back().pooling = parse_choice<recognition::Pooling>(w[0], "--descriptors " + s);
        dwins.back().length = positive_int("--descriptors", w[1]);
        dwins.back().train_sampling = parse_choice<recognition::Sampling>(w[2], "--descriptors " + s);
      }
      if (dvars.empty()) dvars.push_back(rp.descriptor), dwins.push_back(rp.window);
      std::vector<ClassifierParams> cvars;
      for (const auto& s : split(classifiers)) cvars.push_back(parse_classifier(s, rp.classifier));
      if (cvars.empty()) cvars.push_back(rp.classifier);

      std::unique_ptr<recognition::ActionModel> given;
      if (!model_path.empty()) {
        given = std::make_unique<recognition::ActionModel>(recognition::ActionModel::load(model_path));
        dvars = {given->descriptor};
        dwins = {given->window};
      }
      std::vector<std::string> classes = split(actions);
      std::vector<recognition::ManifestClip> train_m, test_m;
      if (!manifest.empty()) train_m = recognition::read_manifest(manifest);
      if (protocol == "split") {
        if (test.empty()) throw InputError("split: needs --test");
        test_m = recognition::read_manifest(test);
        if (!given && train_m.empty()) throw InputError("split: needs --manifest (to train) or --model");
      } else if (train_m.empty() && features_in.empty()) {
        throw InputError("loao: needs --manifest (or --features)");
      }
      if (given && classes.empty()) classes = given->classes;
      if (classes.empty())
        for (const auto* ms : {&train_m, &test_m})
          for (const auto& c : *ms)
            if (std::find(classes.begin(), classes.end(), c.action) == classes.end()) classes.push_back(c.action);

      auto t0 = std::chrono::steady_clock::now();
      // After the variants, each variant's turned views (classifier.augment_turn_deg: training
      // copies; with test_turns also the test clips' other views).
      const ClassifierParams& view_params = given ? given->classifier_params : rp.classifier;
      std::vector<DescriptorParams> xvars = dvars;
      const size_t turns = recognition::training_views(rp.descriptor, view_params).size() - 1;
      for (const auto& d : dvars) {
        auto views = recognition::training_views(d, view_params);
        xvars.insert(xvars.end(), views.begin() + 1, views.end());
      }
      auto turned = [&](size_t dv, size_t k) { return dvars.size() + dv * turns + k; };
      // A clip's other test views of variant dv (none without test_turns).
      auto test_turned = [&](const Clip& c, size_t dv, bool test_turns) {
        std::vector<const recognition::FrameDescriptors*> out;
        for (size_t k = 0; test_turns && k < turns; ++k) out.push_back(&c.variants.at(turned(dv, k)));
        return out;
      };
      if (view_params.test_turns && !features_in.empty())
        throw InputError("test_turns: the turned views are not in features files (run the pipeline: --manifest)");
      std::vector<Clip> train_clips = extract(train_m, classes, xvars, config, options);
      std::vector<std::vector<recognition::LabelledClip>> scene_tracks(dvars.size());
      if (!features_in.empty()) {
        // Saved descriptors (actiond-train --features-out): the config's descriptor only.
        dvars = {rp.descriptor};
        dwins = {rp.window};
        for (const auto& file : features_in) {
          std::vector<std::string> saved;
          for (auto& lc : recognition::load_features(file, saved, rp.descriptor)) {
            if (!lc.frame_labels.empty()) scene_tracks[0].push_back(std::move(lc));
            else train_clips.push_back({"", saved[size_t(lc.label)], lc.actor, lc.label, {std::move(lc.frames)}});
          }
          if (!classes.empty() && classes != saved) throw InputError("the classes of " + file + " differ from --actions or the other files");
          classes = saved;
        }
      }
      std::vector<Clip> test_clips = protocol == "split" ? extract(test_m, classes, view_params.test_turns ? xvars : dvars, config, options)
                                                         : std::vector<Clip>{};
      // Scene tracks join every fold's training set (their actors are not the clips' actors).
      if (!train_scenes.empty())
        for (const auto& sc : recognition::read_manifest(train_scenes)) {
          auto collector = app::collect_scene(sc.path, config, options, classes, dvars);
          for (size_t dv = 0; dv < dvars.size(); ++dv)
            for (auto& lc : app::scene_clips(collector, dv, rp.window.length)) scene_tracks[dv].push_back(std::move(lc));
        }
      recognition::SceneWindows how;
      how.stride = scene_stride;
      std::vector<std::string> train_classes = classes;
      if (transition) how.transition = int(classes.size()), train_classes.push_back(recognition::kTransitionClass);
      double extract_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::set<std::string> actors;
      for (const auto& c : train_clips) actors.insert(c.actor);
      std::printf("%s: %zu clips (%zu actors), %zu test clips, %zu classes, pipeline + descriptors %.1f s\n",
                  protocol.c_str(), train_clips.size(), actors.size(), test_clips.size(), classes.size(), extract_s);

      std::vector<Result> results;
      for (size_t dv = 0; dv < dvars.size(); ++dv)
        for (const auto& cp : given ? std::vector<ClassifierParams>{given->classifier_params} : cvars) {
          Result r{descriptor_name(dvars[dv]), given ? given->classifier->kind() : classifier_name(cp),
                   recognition::ConfusionMatrix(classes), 0, {}, {}, {}};
          auto t1 = std::chrono::steady_clock::now();
          auto as_labelled = [&](const Clip& c) {
            recognition::LabelledClip l{c.label, c.actor, false, c.variants[dv], {}};
            return l;
          };
          std::vector<recognition::LabelledClip> lab, lab_turned;
          for (const auto& c : train_clips) lab.push_back(as_labelled(c));
          for (const auto& c : train_clips)
            for (size_t k = 0; k < turns && c.variants.size() > dvars.size(); ++k)
              lab_turned.push_back({c.label, c.actor, true, c.variants[turned(dv, k)], {}});
          if (protocol == "loao") {
            for (const auto& actor : actors) {
              std::vector<const recognition::LabelledClip*> tr;
              for (const auto* ls : {&lab, &lab_turned})
                for (const auto& l : *ls)
                  if (l.actor != actor && !l.frames.empty()) tr.push_back(&l);
              for (const auto& l : scene_tracks[dv]) tr.push_back(&l);
              auto m = recognition::train_model(tr, train_classes, dvars[dv], dwins[dv], cp, "", how);
              for (size_t i = 0; i < lab.size(); ++i)
                if (const auto& l = lab[i]; l.actor == actor) {
                  auto p = recognition::classify_clip(m, l.frames, test_turned(train_clips[i], dv, cp.test_turns));
                  r.confusion.add(l.label, p.label < 0 ? (l.label + 1) % int(classes.size()) : p.label);
                  r.scores.push_back(p.scores), r.truth.push_back(l.label);
                  auto& n = r.per_actor[actor];
                  n.first += p.label == l.label, ++n.second;
                }
            }
          } else {
            recognition::ActionModel trained;
            const recognition::ActionModel* m = given.get();
            if (!m) {
              std::vector<const recognition::LabelledClip*> tr;
              for (const auto* ls : {&lab, &lab_turned})
                for (const auto& l : *ls)
                  if (!l.frames.empty()) tr.push_back(&l);
              for (const auto& l : scene_tracks[dv]) tr.push_back(&l);
              trained = recognition::train_model(tr, train_classes, dvars[dv], dwins[dv], cp, "", how);
              m = &trained;
            }
            for (const auto& c : test_clips) {
              int truth = m->class_index(c.action);
              if (truth < 0) continue;
              auto p = recognition::classify_clip(*m, c.variants[dv], test_turned(c, dv, m->classifier_params.test_turns));
              r.confusion.add(truth, p.label < 0 ? (truth + 1) % int(m->classes.size()) : p.label);
            }
          }
          r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
          print_result(r, results.empty());
          results.push_back(std::move(r));
        }
      // --fuse W: the first and the last result's clip scores, (1 - W) first + W last (an
      // experiment: the daemon runs one model).
      if (fuse > 0 && protocol == "loao" && results.size() >= 2 && results.front().truth == results.back().truth) {
        const Result &a = results.front(), &b = results.back();
        Result f{a.descriptor + "+" + b.descriptor, a.classifier + "+" + b.classifier, recognition::ConfusionMatrix(classes), 0, {}, {}, {}};
        for (size_t i = 0; i < a.scores.size(); ++i) {
          Eigen::VectorXf s = (1 - float(fuse)) * a.scores[i] + float(fuse) * b.scores[i];
          Eigen::Index best = 0;
          s.maxCoeff(&best);
          f.confusion.add(a.truth[i], int(best));
        }
        print_result(f, false);
        results.push_back(std::move(f));
      }
      auto& arr = report["results"] = nlohmann::json::array();
      for (const auto& r : results) {
        nlohmann::json j;
        j["descriptor"] = r.descriptor, j["classifier"] = r.classifier;
        r.confusion.to_json(j["confusion"]);
        j["accuracy"] = r.confusion.accuracy(), j["mean_precision"] = r.confusion.mean_precision();
        for (const auto& [actor, n] : r.per_actor) j["per_actor_accuracy"][actor] = double(n.first) / std::max(1, n.second);
        arr.push_back(std::move(j));
      }
      report["accuracy"] = results.front().confusion.accuracy();
      report["mean_precision"] = results.front().confusion.mean_precision();
      report["actors"] = actors.size();
      report["clips"] = train_clips.size() + test_clips.size();
      results.front().confusion.to_json(report["confusion"]);
      if (!svg_path.empty()) {
        std::ofstream f(svg_path);
        f << results.front().confusion.svg(title.empty() ? results.front().descriptor + " " + results.front().classifier
                                                         : title);
        if (!f) throw InputError(svg_path + ": cannot write");
      }
    } else {
      usage();
      return 2;
    }
    if (!json_path.empty()) {
      std::ofstream f(json_path);
      f << report.dump(2) << '\n';
      if (!f) throw InputError(json_path + ": cannot write");
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "actiond-eval: %s\n", e.what());
    return 1;
  }
}
