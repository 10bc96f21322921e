// actiond-train: runs the real pipeline over every clip of a data set and fits an action model.
//   actiond-train --manifest DATA/manifest.json --out MODEL [--config FILE] [--masks]
//                 [--set recognition.classifier.type=gmm ...] [--actions a,b,...]
//                 [--scenes SCENES/manifest.json [--transition]] [--features-out FILE | --features FILE]
// The model records the descriptor, window, normalisation, PCA, classifier and class names.
// Continuous scenes add the sliding windows of every track, labelled by the truth of their frames
// (training.hpp: windows over two actions are left out, or with --transition form a class of
// their own that the recogniser never reports).
#include "actiond/app/clip_runner.hpp"
#include "actiond/app/config.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/recognition/manifest.hpp"
#include "actiond/recognition/training.hpp"
#include "common/cli.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

using namespace actiond;

namespace {

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, ',');)
    if (!x.empty()) out.push_back(x);
  return out;
}

// The command line (see add_train_options).
struct TrainArgs {
  std::string manifest, out, config_path, actions, scenes, features_out, level = "warn";
  std::vector<std::string> features_in, sets;
  bool transition = false;
  int scene_stride = 0;
  app::ClipOptions options;
};

void add_train_options(CLI::App& cli, TrainArgs& o) {
  cli.add_option("--manifest", o.manifest, "the clips to train on (DATA/manifest.json)");
  cli.add_option("--out", o.out, "the model file to write")->required();
  cli.add_option("--config", o.config_path, "config file (default: the built-in defaults)");
  cli.add_option("--set", o.sets,
                 "KEY=VALUE: override one config key, e.g. recognition.classifier.type=gmm, "
                 "recognition.descriptor.nx=5 (repeatable)");
  cli.add_flag("--masks", o.options.use_masks, "take people from the instance masks instead of the detector");
  cli.add_option("--actions", o.actions,
                 "A,B,...: only these actions (default: every action in the manifest)");
  cli.add_option(
      "--scenes", o.scenes,
      "also train on the continuous scenes of this manifest (actiond-synth scene writes it): every "
      "track's sliding windows, labelled by the frame truth (with the detector: the person under most "
      "of the detection)");
  cli.add_flag(
      "--transition", o.transition,
      "scenes: windows that straddle two actions become the class 'transition' (never reported as an "
      "action) instead of being left out");
  cli.add_option("--scene-stride", o.scene_stride,
                 "scenes: frames between training windows (default: "
                 "window.sliding_stride)")
      ->check(CLI::Range(1, 1000000));
  cli.add_option("--features-out", o.features_out,
                 "also save the per-frame descriptors and labels (to retrain without the pipeline)");
  cli.add_option(
      "--features", o.features_in,
      "train on saved descriptors instead of running the pipeline (repeatable; --manifest and --scenes "
      "are then not needed; the descriptor config must be the same)");
  cli.add_option("--log-level", o.level, "trace|debug|info|warn|error|off (default warn)");
}

// The descriptors saved by --features-out, and their classes (the same in every file).
std::vector<recognition::LabelledClip> load_saved(const TrainArgs& a, const recognition::DescriptorParams& dp,
                                                  std::vector<std::string>& classes) {
  std::vector<recognition::LabelledClip> data;
  for (const auto& file : a.features_in) {
    std::vector<std::string> saved;
    for (auto& lc : recognition::load_features(file, saved, dp)) data.push_back(std::move(lc));
    if (!classes.empty() && classes != saved)
      throw InputError("the classes of " + file + " differ from --actions or the other files");
    classes = saved;
  }
  return data;
}

// Every clip of --manifest and every scene of --scenes through the pipeline: the labelled
// descriptors (and turned copies), saved to --features-out when asked.
std::vector<recognition::LabelledClip> run_pipeline(const TrainArgs& a, const app::Config& config,
                                                    std::vector<std::string>& classes) {
  const auto& rp = config.recognition;
  std::vector<recognition::LabelledClip> data;
  auto clips =
      a.manifest.empty() ? std::vector<recognition::ManifestClip>{} : recognition::read_manifest(a.manifest);
  if (classes.empty()) {
    for (const auto& c : clips)
      if (std::find(classes.begin(), classes.end(), c.action) == classes.end()) classes.push_back(c.action);
  }
  if (classes.empty()) throw InputError("no classes: give --actions or a clip manifest");
  size_t done = 0;
  for (const auto& clip : clips) {
    auto it = std::find(classes.begin(), classes.end(), clip.action);
    if (it == classes.end()) continue;
    recognition::ClipFeatureCollector collector(recognition::training_views(rp.descriptor, rp.classifier));
    app::run_clip(clip.path, config, a.options, [&](const app::ClipFrame& f) {
      for (const auto& p : f.people) collector.add(p.track, p.flow);
    });
    auto views = collector.main_track();
    const bool found = !views[0].empty();
    if (!found)
      std::fprintf(stderr, "actiond-train: %s: no person with flow found, skipped\n", clip.path.c_str());
    for (size_t v = 0; v < views.size() && found; ++v) {
      recognition::LabelledClip lc;
      lc.label = int(it - classes.begin());
      lc.actor = clip.actor;
      lc.frames = std::move(views[v]);
      lc.augmented = v > 0;  // turned copies (augment_turn_deg)
      data.push_back(std::move(lc));
    }
    if (++done % 20 == 0) std::fprintf(stderr, "  %zu/%zu clips\n", done, clips.size());
  }
  if (!a.scenes.empty())
    for (const auto& sc : recognition::read_manifest(a.scenes)) {
      auto collector = app::collect_scene(sc.path, config, a.options, classes, {rp.descriptor});
      for (auto& lc : app::scene_clips(collector, 0, rp.window.length)) data.push_back(std::move(lc));
      std::fprintf(stderr, "  scene %s: %zu tracks in all\n", sc.path.c_str(), data.size());
    }
  if (!a.features_out.empty()) recognition::save_features(a.features_out, classes, rp.descriptor, data);
  return data;
}

int train(const TrainArgs& a) {
  log::set_level(a.level);
  app::Config config;  // not a ?: of two Configs, which GCC 12 -O3 takes for a maybe-uninitialized string
  if (!a.config_path.empty()) config = app::load_config(a.config_path);
  app::OptionTable table = app::make_option_table(config);
  for (const auto& s : a.sets) table.load_override(s);
  const auto& rp = config.recognition;

  std::vector<std::string> classes = split(a.actions);
  auto t0 = std::chrono::steady_clock::now();
  const std::vector<recognition::LabelledClip> data =
      !a.features_in.empty() ? load_saved(a, rp.descriptor, classes) : run_pipeline(a, config, classes);
  double extract_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  recognition::SceneWindows how;
  how.stride = a.scene_stride;
  if (a.transition) {
    how.transition = int(classes.size());
    classes.push_back(recognition::kTransitionClass);
  }
  std::vector<const recognition::LabelledClip*> ptrs;
  size_t n_scene = 0;
  size_t n_augmented = 0;
  for (const auto& d : data)
    ptrs.push_back(&d), n_scene += !d.frame_labels.empty(), n_augmented += d.augmented;
  const std::string trained_on =
      !a.features_in.empty() ? "features " + a.features_in[0] + (a.features_in.size() > 1 ? " ..." : "")
                             : a.manifest + (a.scenes.empty() ? "" : " + scenes " + a.scenes);
  auto model =
      recognition::train_model(ptrs, classes, rp.descriptor, rp.window, rp.classifier, trained_on, how);
  model.save(a.out);
  const std::string pca = model.pca.enabled() ? std::to_string(model.pca.dims()) + " PCA dims" : "no PCA";
  std::printf(
      "trained %s on %zu clips (and %zu turned copies) and %zu scene tracks (%d sequences, %zu classes, %d "
      "features, "
      "%s) in %.1f s; wrote %s\n",
      model.classifier->kind().c_str(), data.size() - n_scene - n_augmented, n_augmented, n_scene,
      model.sequences, classes.size(), model.feature_size(), pca.c_str(), extract_s, a.out.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  TrainArgs args;
  if (auto code = tools::parse_into(
          "actiond-train", "Runs the real pipeline over every clip of a data set and fits an action model.",
          add_train_options, args, argc, argv))
    return *code;
  if (args.manifest.empty() && args.features_in.empty() && args.scenes.empty()) {
    std::fprintf(stderr,
                 "actiond-train: one of --manifest, --scenes or --features is required\n"
                 "run 'actiond-train --help' for the options\n");
    return 2;
  }
  try {
    return train(args);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "actiond-train: %s\n", e.what());
    return 1;
  }
}
