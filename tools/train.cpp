// actiond-train: runs the real pipeline over every clip of a data set and fits an action model.
//   actiond-train --manifest DATA/manifest.json --out MODEL [--config FILE] [--masks]
//                 [--set recognition.classifier.type=gmm ...] [--actions a,b,...]
// The model records the descriptor, window, normalisation, PCA, classifier and class names.
#include "actiond/app/clip_runner.hpp"
#include "actiond/app/config.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/recognition/manifest.hpp"
#include "actiond/recognition/training.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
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
      "  --log-level LEVEL    trace|debug|info|warn|error|off (default warn)");
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, ',');)
    if (!x.empty()) out.push_back(x);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string manifest, out, config_path, actions, level = "warn";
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
      else if (a == "--log-level") level = next();
      else if (a == "-h" || a == "--help") return usage(), 0;
      else throw InputError("unknown option " + a);
    } catch (const InputError& e) {
      std::fprintf(stderr, "actiond-train: %s\n", e.what());
      return 2;
    }
  }
  if (manifest.empty() || out.empty()) return usage(), 2;
  try {
    log::set_level(level);
    app::Config config = config_path.empty() ? app::Config{} : app::load_config(config_path);
    app::OptionTable table = app::make_option_table(config);
    for (const auto& s : sets) table.load_override(s);
    const auto& rp = config.recognition;

    auto clips = recognition::read_manifest(manifest);
    std::vector<std::string> classes = split(actions);
    if (classes.empty()) {
      for (const auto& c : clips)
        if (std::find(classes.begin(), classes.end(), c.action) == classes.end()) classes.push_back(c.action);
    }
    std::vector<recognition::LabelledClip> data;
    auto t0 = std::chrono::steady_clock::now();
    size_t done = 0;
    for (const auto& clip : clips) {
      auto it = std::find(classes.begin(), classes.end(), clip.action);
      if (it == classes.end()) continue;
      recognition::ClipFeatureCollector collector({rp.descriptor});
      app::run_clip(clip.path, config, options, [&](const app::ClipFrame& f) {
        for (const auto& p : f.people) collector.add(p.track, p.flow);
      });
      recognition::LabelledClip lc;
      lc.label = int(it - classes.begin());
      lc.actor = clip.actor;
      lc.frames = collector.main_track()[0];
      if (lc.frames.empty()) std::fprintf(stderr, "actiond-train: %s: no person with flow found, skipped\n", clip.path.c_str());
      else data.push_back(std::move(lc));
      if (++done % 20 == 0) std::fprintf(stderr, "  %zu/%zu clips\n", done, clips.size());
    }
    double extract_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::vector<const recognition::LabelledClip*> ptrs;
    for (const auto& d : data) ptrs.push_back(&d);
    auto model = recognition::train_model(ptrs, classes, rp.descriptor, rp.window, rp.classifier, manifest);
    model.save(out);
    std::printf("trained %s on %zu clips (%d sequences, %zu classes, %d PCA dims) in %.1f s; wrote %s\n",
                model.classifier->kind().c_str(), data.size(), model.sequences, classes.size(),
                model.pca.enabled() ? model.pca.dims() : model.sequence_size(), extract_s, out.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "actiond-train: %s\n", e.what());
    return 1;
  }
}
