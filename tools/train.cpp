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

#include <algorithm>
#include <chrono>
#include <fstream>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

using namespace actiond;

namespace {

void usage() {
  std::puts(
      "usage: actiond-train --manifest FILE --out MODEL [options]\n"
      "  --config FILE        config file (default: the built-in defaults)\n"
      "  --set KEY=VALUE      override one config key, e.g. recognition.classifier.type=gmm,\n"
      "                       recognition.descriptor.nx=5 (repeatable)\n"
      "  --masks              take people from the instance masks instead of the detector\n"
      "  --actions A,B,...    only these actions (default: every action in the manifest)\n"
      "  --scenes FILE        also train on the continuous scenes of this manifest (actiond-synth scene\n"
      "                       writes it): every track's sliding windows, labelled by the frame truth\n"
      "                       (with the detector: the person under most of the detection)\n"
      "  --transition         scenes: windows that straddle two actions become the class 'transition'\n"
      "                       (never reported as an action) instead of being left out\n"
      "  --scene-stride N     scenes: frames between training windows (default: window.sliding_stride)\n"
      "  --features-out FILE  also save the per-frame descriptors and labels (to retrain without the pipeline)\n"
      "  --features FILE      train on saved descriptors instead of running the pipeline (repeatable; --manifest and\n"
      "                       --scenes are then not needed; the descriptor config must be the same)\n"
      "  --log-level LEVEL    trace|debug|info|warn|error|off (default warn)");
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, ',');)
    if (!x.empty()) out.push_back(x);
  return out;
}

int positive_int(const std::string& option, const std::string& v) {
  char* end = nullptr;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end || n < 1 || n > 1000000) throw InputError(option + ": expected a positive integer, got '" + v + "'");
  return int(n);
}

}  // namespace

int main(int argc, char** argv) {
  std::string manifest, out, config_path, actions, scenes, features_out, level = "warn";
  std::vector<std::string> features_in;
  bool transition = false;
  int scene_stride = 0;
  std::vector<std::string> sets;
  app::ClipOptions options;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw InputError(a + ": expected a value");
      return argv[++i];
    };
    try {
      if (a == "--manifest") manifest = next();
      else if (a == "--out") out = next();
      else if (a == "--config") config_path = next();
      else if (a == "--set") sets.push_back(next());
      else if (a == "--masks") options.use_masks = true;
      else if (a == "--actions") actions = next();
      else if (a == "--scenes") scenes = next();
      else if (a == "--transition") transition = true;
      else if (a == "--scene-stride") scene_stride = positive_int(a, next());
      else if (a == "--features-out") features_out = next();
      else if (a == "--features") features_in.push_back(next());
      else if (a == "--log-level") level = next();
      else if (a == "-h" || a == "--help") return usage(), 0;
      else throw InputError("unknown option " + a);
    } catch (const InputError& e) {
      std::fprintf(stderr, "actiond-train: %s\n", e.what());
      return 2;
    }
  }
  if ((manifest.empty() && features_in.empty() && scenes.empty()) || out.empty()) return usage(), 2;
  try {
    log::set_level(level);
    app::Config config = config_path.empty() ? app::Config{} : app::load_config(config_path);
    app::OptionTable table = app::make_option_table(config);
    for (const auto& s : sets) table.load_override(s);
    const auto& rp = config.recognition;

    std::vector<std::string> classes = split(actions);
    std::vector<recognition::LabelledClip> data;
    auto t0 = std::chrono::steady_clock::now();
    if (!features_in.empty()) {
      for (const auto& file : features_in) {
        std::vector<std::string> saved;
        for (auto& lc : recognition::load_features(file, saved, rp.descriptor)) data.push_back(std::move(lc));
        if (!classes.empty() && classes != saved) throw InputError("the classes of " + file + " differ from --actions or the other files");
        classes = saved;
      }
    } else {
      auto clips = manifest.empty() ? std::vector<recognition::ManifestClip>{} : recognition::read_manifest(manifest);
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
        app::run_clip(clip.path, config, options, [&](const app::ClipFrame& f) {
          for (const auto& p : f.people) collector.add(p.track, p.flow);
        });
        auto views = collector.main_track();
        const bool found = !views[0].empty();
        if (!found) std::fprintf(stderr, "actiond-train: %s: no person with flow found, skipped\n", clip.path.c_str());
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
      if (!scenes.empty())
        for (const auto& sc : recognition::read_manifest(scenes)) {
          auto collector = app::collect_scene(sc.path, config, options, classes, {rp.descriptor});
          for (auto& lc : app::scene_clips(collector, 0, rp.window.length)) data.push_back(std::move(lc));
          std::fprintf(stderr, "  scene %s: %zu tracks in all\n", sc.path.c_str(), data.size());
        }
      if (!features_out.empty()) recognition::save_features(features_out, classes, rp.descriptor, data);
    }
    double extract_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    recognition::SceneWindows how;
    how.stride = scene_stride;
    if (transition) {
      how.transition = int(classes.size());
      classes.push_back(recognition::kTransitionClass);
    }
    std::vector<const recognition::LabelledClip*> ptrs;
    size_t n_scene = 0;
    size_t n_augmented = 0;
    for (const auto& d : data) ptrs.push_back(&d), n_scene += !d.frame_labels.empty(), n_augmented += d.augmented;
    const std::string trained_on = !features_in.empty() ? "features " + features_in[0] + (features_in.size() > 1 ? " ..." : "")
                                   : manifest + (scenes.empty() ? "" : " + scenes " + scenes);
    auto model = recognition::train_model(ptrs, classes, rp.descriptor, rp.window, rp.classifier, trained_on, how);
    model.save(out);
    const std::string pca = model.pca.enabled() ? std::to_string(model.pca.dims()) + " PCA dims" : "no PCA";
    std::printf("trained %s on %zu clips (and %zu turned copies) and %zu scene tracks (%d sequences, %zu classes, %d features, "
                "%s) in %.1f s; wrote %s\n",
                model.classifier->kind().c_str(), data.size() - n_scene - n_augmented, n_augmented, n_scene, model.sequences, classes.size(),
                model.feature_size(), pca.c_str(), extract_s, out.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "actiond-train: %s\n", e.what());
    return 1;
  }
}
