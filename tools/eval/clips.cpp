// actiond-eval clips: action recognition measured with the real pipeline on every clip.
//   actiond-eval clips --manifest M [--descriptors LIST] [--classifiers LIST]   leave-one-actor-out
//   actiond-eval clips --manifest TRAIN --test TEST   (or --model MODEL --test TEST)   a split
// Prints the confusion matrix, per-class precision and recall, accuracy and mean precision
// (thesis Tables 6.2-6.4); --json FILE writes them ("accuracy" = the first variant's), --svg FILE
// draws the first variant's confusion matrix. The JSON's "protocol" is loao or split.
#include "actiond/app/clip_runner.hpp"
#include "actiond/app/config.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/named_enum.hpp"
#include "actiond/core/log.hpp"
#include "actiond/recognition/confusion_matrix.hpp"
#include "actiond/recognition/manifest.hpp"
#include "actiond/recognition/training.hpp"
#include "common/subcommands.hpp"
#include "eval/common.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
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
using actiond::tools::eval::split;
using recognition::ClassifierParams;
using recognition::DescriptorParams;

int positive_int(const std::string& option, const std::string& v) {
  char* end = nullptr;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end || n < 1 || n > 1000000) throw InputError(option + ": expected a positive integer, got '" + v + "'");
  return int(n);
}

// "NXxNYxNZ", three integers >= 1 and nothing else.
bool parse_grid(const std::string& p, DescriptorParams& d) {
  const auto x1 = p.find('x'), x2 = x1 == std::string::npos ? x1 : p.find('x', x1 + 1);
  int g[3] = {0, 0, 0};
  if (x2 == std::string::npos || !CLI::detail::lexical_cast(p.substr(0, x1), g[0]) ||
      !CLI::detail::lexical_cast(p.substr(x1 + 1, x2 - x1 - 1), g[1]) ||
      !CLI::detail::lexical_cast(p.substr(x2 + 1), g[2]) || g[0] < 1 || g[1] < 1 || g[2] < 1)
    return false;
  d.nx = g[0], d.ny = g[1], d.nz = g[2];
  return true;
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
    else if (p[0] == 't' && CLI::detail::lexical_cast(p.substr(1), d.motion_threshold)) continue;
    else if (!parse_grid(p, d))
      throw InputError("--descriptors " + spec + ": expected a grid NXxNYxNZ, none|cloud or noocc, got " + p);
  }
  return d;
}

std::string descriptor_name(const DescriptorParams& d) {
  char threshold[32] = "";
  if (d.motion_threshold > 0) std::snprintf(threshold, sizeof threshold, ":t%g", d.motion_threshold);
  return std::string(enum_name(d.features)) + ":" + std::to_string(d.nx) + "x" + std::to_string(d.ny) + "x" +
         std::to_string(d.nz) + (d.facing == recognition::Facing::none ? ":none" : "") + (d.occupancy ? "" : ":noocc") + threshold;
}

ClassifierParams parse_classifier(const std::string& spec, ClassifierParams c) {
  std::string s = spec;
  if (s.ends_with("-nopca")) c.pca_variance = 0, s = s.substr(0, s.size() - 6);
  using recognition::ClassifierType, recognition::Metric, recognition::Covariance;
  if (s == "nn" || s == "knn") c.type = parse_choice<ClassifierType>(s, "--classifiers"), c.metric = Metric::euclidean;
  else if (s == "nn-maha" || s == "knn-maha")
    c.type = parse_choice<ClassifierType>(s.substr(0, s.find('-')), "--classifiers"), c.metric = Metric::mahalanobis;
  else if (s == "gmm" || s == "gmm-diag") c.type = ClassifierType::gmm, c.gmm_covariance = Covariance::diagonal;
  else if (s == "gmm-full") c.type = ClassifierType::gmm, c.gmm_covariance = Covariance::full;
  else if (s == "lda") c.type = ClassifierType::lda;
  else if (s == "crc") c.type = ClassifierType::crc;
  else if (s == "svm") c.type = ClassifierType::svm;
  else if (s == "kelm") c.type = ClassifierType::kelm;
  else throw InputError("--classifiers: unknown classifier " + spec);
  return c;
}

std::string classifier_name(const ClassifierParams& c) {
  using recognition::ClassifierType;
  std::string n(enum_name(c.type));
  if (c.type != ClassifierType::gmm && c.metric == recognition::Metric::mahalanobis) n += "-maha";
  if (c.type == ClassifierType::gmm && c.gmm_covariance == recognition::Covariance::full) n += "-full";
  if (c.type == ClassifierType::kelm && c.kelm_kernel == recognition::KelmKernel::blocks) n += "-blocks";  // reduces each block itself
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

// The command line.
struct ClipsArgs {
  std::string manifest, test, model_path, config_path, actions, json_path, svg_path, title, level = "warn";
  std::string descriptors, classifiers, train_scenes;
  std::vector<std::string> sets, features_in;
  bool transition = false;
  int scene_stride = 0;
  double fuse = 0;
  app::ClipOptions options;
};

void add_clips_options(CLI::App& app, ClipsArgs& o) {
  app.add_option("--manifest", o.manifest, "data set (leave-one-actor-out: all clips; with --test: the training clips)");
  app.add_option("--test", o.test, "the test data set: train on --manifest (or take --model), test on this");
  app.add_option("--scenes", o.train_scenes, "also train (every fold) on the continuous scenes of this manifest");
  app.add_option("--scene-stride", o.scene_stride, "with --scenes: frames between scene training windows (actiond-train)")
      ->check(actiond::tools::at_least(1));
  app.add_option("--features", o.features_in,
                 "clips and scene tracks saved by actiond-train --features-out (repeatable) instead of running the "
                 "pipeline (the config's descriptor only)");
  app.add_flag("--transition", o.transition, "with --scenes: windows over two actions form a transition class (actiond-train)");
  app.add_option("--model", o.model_path, "with --test: test this model instead of training one");
  app.add_option("--descriptors", o.descriptors,
                 "descriptor variants FEATURES:NXxNYxNZ[:none][:noocc][:tTHRESHOLD] (FEATURES: mean, median, kinematic or "
                 "dmm; tTHRESHOLD: dmm motion_threshold), with @POOLING/LENGTH/SAMPLING a window of its own (e.g. "
                 "@concat/10/sliding), e.g. mean:3x3x4,median:3x3x4,kinematic:2x2x2 (default: the config's)");
  app.add_option("--fuse", o.fuse, "leave-one-actor-out: also score the first and the last result's clip scores fused, "
                                   "(1 - W) first + W last")
      ->check(CLI::Validator(
          [](std::string& text) {
            double w = 0;
            return CLI::detail::lexical_cast(text, w) && w > 0 && w < 1
                       ? std::string()
                       : "expected a weight in (0, 1), got '" + text + "'";
          },
          "W in (0, 1)"));
  app.add_option("--classifiers", o.classifiers,
                 "nn, nn-maha, knn, knn-maha, gmm, gmm-full, lda, crc, svm, kelm; suffix -nopca (default: the config's)");
  app.add_option("--actions", o.actions, "A,B,...: only these actions");
  actiond::tools::eval::add_config_options(app, o.config_path, o.sets);
  app.add_flag("--masks", o.options.use_masks, "people from the instance masks");
  app.add_option("--json", o.json_path, "write the figures as JSON");
  app.add_option("--svg", o.svg_path, "draw the (first variant's) confusion matrix");
  app.add_option("--title", o.title, "title of the picture");
  app.add_option("--log-level", o.level, "(default warn)");
}

// What one run of the clips protocols works on: the variants, the clips with their descriptors,
// the scene tracks that join every fold's training set.
struct Experiment {
  std::string protocol;  // loao or split
  std::vector<DescriptorParams> dvars;
  std::vector<recognition::WindowParams> dwins;  // per variant: the config's, or the spec's @POOLING/LENGTH/SAMPLING
  std::vector<ClassifierParams> cvars;
  std::unique_ptr<recognition::ActionModel> given;  // --model
  std::vector<std::string> classes, train_classes;
  std::vector<recognition::ManifestClip> train_m, test_m;
  std::vector<Clip> train_clips, test_clips;
  std::vector<std::vector<recognition::LabelledClip>> scene_tracks;  // per descriptor variant
  recognition::SceneWindows how;
  std::set<std::string> actors;
  size_t turns = 0;  // turned views per variant (classifier.augment_turn_deg)

  // After the variants, each variant's turned views (classifier.augment_turn_deg: training
  // copies; with test_turns also the test clips' other views).
  size_t turned(size_t dv, size_t k) const { return dvars.size() + dv * turns + k; }
  // A clip's other test views of variant dv (none without test_turns).
  std::vector<const recognition::FrameDescriptors*> test_turned(const Clip& c, size_t dv, bool test_turns) const {
    std::vector<const recognition::FrameDescriptors*> out;
    for (size_t k = 0; test_turns && k < turns; ++k) out.push_back(&c.variants.at(turned(dv, k)));
    return out;
  }
};

// The descriptor and classifier variants (--descriptors, --classifiers; the model's with --model).
void parse_variants(const ClipsArgs& o, const app::Config& config, Experiment& e) {
  const auto& rp = config.recognition;
  auto& dvars = e.dvars;
  auto& dwins = e.dwins;
  for (const auto& s : split(o.descriptors)) {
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
  for (const auto& s : split(o.classifiers)) e.cvars.push_back(parse_classifier(s, rp.classifier));
  if (e.cvars.empty()) e.cvars.push_back(rp.classifier);

  if (!o.model_path.empty()) {
    e.given = std::make_unique<recognition::ActionModel>(recognition::ActionModel::load(o.model_path));
    dvars = {e.given->descriptor};
    dwins = {e.given->window};
  }
}

// The manifests, and the classes: --actions, else the model's, else every action of the manifests.
void read_manifests(const ClipsArgs& o, Experiment& e) {
  e.classes = split(o.actions);
  if (!o.manifest.empty()) e.train_m = recognition::read_manifest(o.manifest);
  if (e.protocol == "split") {
    e.test_m = recognition::read_manifest(o.test);
    if (!e.given && e.train_m.empty()) throw InputError("split: needs --manifest (to train) or --model");
  } else if (e.train_m.empty() && o.features_in.empty()) {
    throw InputError("loao: needs --manifest (or --features)");
  }
  if (e.given && e.classes.empty()) e.classes = e.given->classes;
  if (e.classes.empty())
    for (const auto* ms : {&e.train_m, &e.test_m})
      for (const auto& c : *ms)
        if (std::find(e.classes.begin(), e.classes.end(), c.action) == e.classes.end()) e.classes.push_back(c.action);
}

// Saved descriptors (actiond-train --features-out): the config's descriptor only.
void load_saved_features(const ClipsArgs& o, const app::Config& config, Experiment& e) {
  const auto& rp = config.recognition;
  e.dvars = {rp.descriptor};
  e.dwins = {rp.window};
  for (const auto& file : o.features_in) {
    std::vector<std::string> saved;
    for (auto& lc : recognition::load_features(file, saved, rp.descriptor)) {
      if (!lc.frame_labels.empty()) e.scene_tracks[0].push_back(std::move(lc));
      else e.train_clips.push_back({"", saved[size_t(lc.label)], lc.actor, lc.label, {std::move(lc.frames)}});
    }
    if (!e.classes.empty() && e.classes != saved) throw InputError("the classes of " + file + " differ from --actions or the other files");
    e.classes = saved;
  }
}

// Every clip's descriptors (the pipeline, or the saved features) and the scene tracks.
void extract_all(const ClipsArgs& o, const app::Config& config, Experiment& e) {
  const auto& rp = config.recognition;
  const auto& options = o.options;
  auto t0 = std::chrono::steady_clock::now();
  const ClassifierParams& view_params = e.given ? e.given->classifier_params : rp.classifier;
  std::vector<DescriptorParams> xvars = e.dvars;
  e.turns = recognition::training_views(rp.descriptor, view_params).size() - 1;
  for (const auto& d : e.dvars) {
    auto views = recognition::training_views(d, view_params);
    xvars.insert(xvars.end(), views.begin() + 1, views.end());
  }
  if (view_params.test_turns && !o.features_in.empty())
    throw InputError("test_turns: the turned views are not in features files (run the pipeline: --manifest)");
  e.train_clips = extract(e.train_m, e.classes, xvars, config, options);
  e.scene_tracks.resize(e.dvars.size());
  if (!o.features_in.empty()) load_saved_features(o, config, e);
  if (e.protocol == "split")
    e.test_clips = extract(e.test_m, e.classes, view_params.test_turns ? xvars : e.dvars, config, options);
  // Scene tracks join every fold's training set (their actors are not the clips' actors).
  if (!o.train_scenes.empty())
    for (const auto& sc : recognition::read_manifest(o.train_scenes)) {
      auto collector = app::collect_scene(sc.path, config, options, e.classes, e.dvars);
      for (size_t dv = 0; dv < e.dvars.size(); ++dv)
        for (auto& lc : app::scene_clips(collector, dv, rp.window.length)) e.scene_tracks[dv].push_back(std::move(lc));
    }
  e.how.stride = o.scene_stride;
  e.train_classes = e.classes;
  if (o.transition) e.how.transition = int(e.classes.size()), e.train_classes.push_back(recognition::kTransitionClass);
  double extract_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const auto& c : e.train_clips) e.actors.insert(c.actor);
  std::printf("%s: %zu clips (%zu actors), %zu test clips, %zu classes, pipeline + descriptors %.1f s\n",
              e.protocol.c_str(), e.train_clips.size(), e.actors.size(), e.test_clips.size(), e.classes.size(), extract_s);
}

// Leave-one-actor-out: per actor, train on the others (and the scene tracks), test on the actor's.
void loao_folds(const Experiment& e, size_t dv, const ClassifierParams& cp, const std::vector<recognition::LabelledClip>& lab,
                const std::vector<recognition::LabelledClip>& lab_turned, Result& r) {
  for (const auto& actor : e.actors) {
    std::vector<const recognition::LabelledClip*> tr;
    for (const auto* ls : {&lab, &lab_turned})
      for (const auto& l : *ls)
        if (l.actor != actor && !l.frames.empty()) tr.push_back(&l);
    for (const auto& l : e.scene_tracks[dv]) tr.push_back(&l);
    auto m = recognition::train_model(tr, e.train_classes, e.dvars[dv], e.dwins[dv], cp, "", e.how);
    for (size_t i = 0; i < lab.size(); ++i)
      if (const auto& l = lab[i]; l.actor == actor) {
        auto p = recognition::classify_clip(m, l.frames, e.test_turned(e.train_clips[i], dv, cp.test_turns));
        r.confusion.add(l.label, p.label < 0 ? (l.label + 1) % int(e.classes.size()) : p.label);
        r.scores.push_back(p.scores), r.truth.push_back(l.label);
        auto& n = r.per_actor[actor];
        n.first += p.label == l.label, ++n.second;
      }
  }
}

// A split: train on all training clips (or take --model), test on the test clips.
void split_test(const Experiment& e, size_t dv, const ClassifierParams& cp, const std::vector<recognition::LabelledClip>& lab,
                const std::vector<recognition::LabelledClip>& lab_turned, Result& r) {
  recognition::ActionModel trained;
  const recognition::ActionModel* m = e.given.get();
  if (!m) {
    std::vector<const recognition::LabelledClip*> tr;
    for (const auto* ls : {&lab, &lab_turned})
      for (const auto& l : *ls)
        if (!l.frames.empty()) tr.push_back(&l);
    for (const auto& l : e.scene_tracks[dv]) tr.push_back(&l);
    trained = recognition::train_model(tr, e.train_classes, e.dvars[dv], e.dwins[dv], cp, "", e.how);
    m = &trained;
  }
  for (const auto& c : e.test_clips) {
    int truth = m->class_index(c.action);
    if (truth < 0) continue;
    auto p = recognition::classify_clip(*m, c.variants[dv], e.test_turned(c, dv, m->classifier_params.test_turns));
    r.confusion.add(truth, p.label < 0 ? (truth + 1) % int(m->classes.size()) : p.label);
  }
}

// One descriptor variant with one classifier.
Result evaluate(const Experiment& e, size_t dv, const ClassifierParams& cp) {
  Result r{descriptor_name(e.dvars[dv]), e.given ? e.given->classifier->kind() : classifier_name(cp),
           recognition::ConfusionMatrix(e.classes), 0, {}, {}, {}};
  auto t1 = std::chrono::steady_clock::now();
  auto as_labelled = [&](const Clip& c) {
    recognition::LabelledClip l{c.label, c.actor, false, c.variants[dv], {}};
    return l;
  };
  std::vector<recognition::LabelledClip> lab, lab_turned;
  for (const auto& c : e.train_clips) lab.push_back(as_labelled(c));
  for (const auto& c : e.train_clips)
    for (size_t k = 0; k < e.turns && c.variants.size() > e.dvars.size(); ++k)
      lab_turned.push_back({c.label, c.actor, true, c.variants[e.turned(dv, k)], {}});
  if (e.protocol == "loao") loao_folds(e, dv, cp, lab, lab_turned, r);
  else split_test(e, dv, cp, lab, lab_turned, r);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  return r;
}

// --fuse W: the first and the last result's clip scores, (1 - W) first + W last (an experiment:
// the daemon runs one model).
void add_fused(const Experiment& e, double fuse, std::vector<Result>& results) {
  if (!(fuse > 0 && e.protocol == "loao" && results.size() >= 2 && results.front().truth == results.back().truth)) return;
  const Result &a = results.front(), &b = results.back();
  Result f{a.descriptor + "+" + b.descriptor, a.classifier + "+" + b.classifier, recognition::ConfusionMatrix(e.classes), 0, {}, {}, {}};
  for (size_t i = 0; i < a.scores.size(); ++i) {
    Eigen::VectorXf s = (1 - float(fuse)) * a.scores[i] + float(fuse) * b.scores[i];
    Eigen::Index best = 0;
    s.maxCoeff(&best);
    f.confusion.add(a.truth[i], int(best));
  }
  print_result(f, false);
  results.push_back(std::move(f));
}

// The figures as JSON (--json) and the first result's confusion matrix as a picture (--svg).
void write_report(const ClipsArgs& o, const Experiment& e, const std::vector<Result>& results) {
  nlohmann::json report;
  report["protocol"] = e.protocol;
  report["masks"] = o.options.use_masks;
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
  report["actors"] = e.actors.size();
  report["clips"] = e.train_clips.size() + e.test_clips.size();
  results.front().confusion.to_json(report["confusion"]);
  if (!o.svg_path.empty()) {
    std::ofstream f(o.svg_path);
    f << results.front().confusion.svg(o.title.empty() ? results.front().descriptor + " " + results.front().classifier
                                                       : o.title);
    if (!f) throw InputError(o.svg_path + ": cannot write");
  }
  if (!o.json_path.empty()) actiond::tools::eval::write_json(o.json_path, report);
}

int eval_clips(const ClipsArgs& o) {
  log::set_level(o.level);
  const app::Config config = actiond::tools::eval::configure(o.config_path, o.sets);

  Experiment e;
  e.protocol = o.test.empty() ? "loao" : "split";
  parse_variants(o, config, e);
  read_manifests(o, e);
  extract_all(o, config, e);
  std::vector<Result> results;
  for (size_t dv = 0; dv < e.dvars.size(); ++dv)
    for (const auto& cp : e.given ? std::vector<ClassifierParams>{e.given->classifier_params} : e.cvars) {
      Result r = evaluate(e, dv, cp);
      print_result(r, results.empty());
      results.push_back(std::move(r));
    }
  add_fused(e, o.fuse, results);
  write_report(o, e, results);
  return 0;
}

actiond::tools::Register reg("clips",
                             "action recognition on labelled clips: leave-one-actor-out, or train and test "
                             "(--test)",
                             actiond::tools::options_then(add_clips_options, eval_clips));

}  // namespace
