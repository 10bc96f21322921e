// actiond-bench recognition: descriptor + rolling window + classification per track per frame,
// with a model of N training sequences, for each classifier. Synthetic person flow clouds (a body
// translating or still, an arm rotating about the shoulder) of about --points points.
#include "common/subcommands.hpp"

#include "actiond/recognition/action_model.hpp"
#include "actiond/recognition/random.hpp"
#include "actiond/recognition/sequence_window.hpp"
#include "actiond/recognition/training.hpp"
#include "actiond/recognition/voxel_descriptor.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

using namespace actiond;
using namespace actiond::recognition;

namespace {

// A person-like cloud: a 0.4 x 0.25 x 1.75 m shell facing +y, an arm whose swing depends on `phase`.
flow::FlowCloud person(int points, int motion, float phase, SplitMix64& rng) {
  flow::FlowCloud f;
  f.resize(size_t(points));
  for (int i = 0; i < points; ++i) {
    float a = float((rng.uniform() - 0.5) * M_PI), z = float(rng.uniform()) * 1.75f;
    float x = 0.2f * std::sin(a), y = 0.12f * std::cos(a), vx = 0, vy = 0, vz = 0;
    if (i % 8 == 0) {  // arm
      float l = float(rng.uniform()) * 0.6f, ang = 0.8f * std::sin(6 * phase) * (motion == 1) - 1.2f;
      float rate = 4.8f * std::cos(6 * phase) * (motion == 1);
      x = 0.25f + l * std::cos(ang), z = 1.45f + l * std::sin(ang), y = 0;
      vx = -l * std::sin(ang) * rate, vz = l * std::cos(ang) * rate;
    }
    if (motion == 2) vy += 1.0f + 0.8f * std::sin(8 * phase) * (z < 0.85f) * (x > 0 ? 1 : -1);
    vx += 0.03f * float(rng.normal()), vy += 0.03f * float(rng.normal()), vz += 0.03f * float(rng.normal());
    f.points.set(size_t(i), x, y, z, 128, 128, 128);
    f.vx[size_t(i)] = vx, f.vy[size_t(i)] = vy, f.vz[size_t(i)] = vz, f.defined[size_t(i)] = 1;
  }
  return f;
}

// The shipped defaults (recognition/params.hpp) unless an option says otherwise; the thesis's
// setting is --features mean --grid 3x3x4 --occ --facing cloud --window 10 --pooling concat --pca 64.
struct RecognitionArgs {
  int train_n = 500, points = 2000, frames = 600;
  std::string json_path;
  DescriptorParams dp;
  WindowParams wp;
  int pca = ClassifierParams{}.pca_max_components;
  double test_turns = 0;  // > 0: classifier test_turns with augment_turn_deg this
  int block_components = ClassifierParams{}.kelm_block_components;  // kelm-blocks (hog pooling)
};

int bench_recognition(const RecognitionArgs& a) {
  const int train_n = a.train_n, points = a.points, frames = a.frames, pca = a.pca;
  const int block_components = a.block_components;
  const std::string& json_path = a.json_path;
  const DescriptorParams& dp = a.dp;
  const WindowParams& wp = a.wp;
  const double test_turns = a.test_turns;
  SplitMix64 rng(1);

  // Training sequences: 3 motions, random phases.
  VoxelDescriptor desc(dp);
  std::vector<Eigen::VectorXf> seqs;
  std::vector<int> labels;
  for (int s = 0; s < train_n; ++s) {
    int motion = s % 3;
    FrameDescriptors clip;
    float phase0 = float(rng.uniform()) * 3;
    for (int f = 0; f < wp.length; ++f) {
      Eigen::VectorXf d;
      desc.compute(person(600, motion, phase0 + f / 30.f, rng), d);
      clip.push_back(d);
    }
    seqs.push_back(gather_sequence(clip, uniform_indices(wp.length, wp.length)));
    labels.push_back(motion);
  }
  // Test clouds, made once.
  std::vector<flow::FlowCloud> clouds;
  for (int f = 0; f < 60; ++f) clouds.push_back(person(points, f / 20, f / 30.f, rng));

  nlohmann::json report;
  report["train_sequences"] = train_n, report["points"] = points, report["frames"] = frames;
  report["descriptor"] = std::string(enum_name(dp.features)) + ":" + std::to_string(dp.nx) + "x" + std::to_string(dp.ny) + "x" + std::to_string(dp.nz);
  report["facing"] = std::string(enum_name(dp.facing));
  report["window"] = wp.length, report["pooling"] = std::string(enum_name(wp.pooling));
  if (wp.pooling == recognition::Pooling::hog)
    report["hog_cells"] = wp.hog_cells, report["hog_bins"] = wp.hog_bins, report["pyramid_split"] = std::string(enum_name(wp.pyramid_split)),
    report["hog_profile"] = wp.hog_profile, report["block_components"] = block_components;
  report["pca_max_components"] = pca;
  report["occupancy"] = dp.occupancy;
  report["test_turns_deg"] = test_turns;
  std::printf("recognition: %d training sequences, %d points per cloud, %s %dx%dx%d grid (facing %s%s), %d-frame window (%s), %d frames\n",
              train_n, points, enum_name(dp.features).data(), dp.nx, dp.ny, dp.nz, enum_name(dp.facing).data(),
              dp.occupancy ? ", occupancy" : "", wp.length, enum_name(wp.pooling).data(), frames);
  struct Variant {
    const char* name;
    std::string type, metric, cov;
    bool blocks = false;
  };
  std::vector<Variant> variants{Variant{"nn", "nn", "euclidean", ""}, Variant{"knn", "knn", "euclidean", ""},
                           Variant{"knn-maha", "knn", "mahalanobis", ""}, Variant{"gmm", "gmm", "", "diagonal"},
                           Variant{"gmm-full", "gmm", "", "full"},
                           Variant{"lda", "lda", "", ""}, Variant{"crc", "crc", "", ""}, Variant{"svm", "svm", "", ""},
                           Variant{"kelm", "kelm", "", ""}};
  if (wp.pooling == recognition::Pooling::hog) variants.push_back(Variant{"kelm-blocks", "kelm", "", "", true});
  for (const Variant& v : variants) {
    ActionModel m;
    m.descriptor = dp, m.window = wp;
    m.classifier_params.type = parse_choice<ClassifierType>(v.type, v.name);
    m.classifier_params.pca_max_components = pca;
    m.classifier_params.augment_turn_deg = test_turns, m.classifier_params.test_turns = test_turns > 0;
    if (!v.metric.empty()) m.classifier_params.metric = parse_choice<Metric>(v.metric, v.name);
    if (!v.cov.empty()) m.classifier_params.gmm_covariance = parse_choice<Covariance>(v.cov, v.name);
    if (v.blocks)
      m.classifier_params.kelm_kernel = recognition::KelmKernel::blocks, m.classifier_params.pca_variance = 0,
      m.classifier_params.kelm_block_components = block_components;
    m.classes = {"still", "wave", "walk"};
    auto t0 = std::chrono::steady_clock::now();
    m.train(seqs, labels);
    double train_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

    // As the daemon's recogniser does it (action_recognizer.cpp): a descriptor and a rolling
    // window per test view.
    std::vector<VoxelDescriptor> views;
    for (const auto& vp : test_views(dp, m.classifier_params)) views.emplace_back(vp);
    std::vector<RollingWindow> windows(views.size(), RollingWindow(wp.length, views[0].size()));
    Eigen::VectorXf frame(views[0].size());
    std::vector<Eigen::VectorXf> seqs_v(views.size());
    Prediction p;
    double desc_s = 0, cls_s = 0;
    int predictions = 0;
    for (int f = 0; f < frames; ++f) {
      auto a = std::chrono::steady_clock::now();
      for (size_t v = 0; v < views.size(); ++v) {
        views[v].compute(clouds[size_t(f) % clouds.size()], frame.data());
        windows[v].push(frame.data());
      }
      auto b = std::chrono::steady_clock::now();
      if (windows[0].full()) {
        for (size_t v = 0; v < views.size(); ++v) windows[v].sequence(seqs_v[v]);
        m.predict(std::span<const Eigen::VectorXf>(seqs_v), p);
        ++predictions;
      }
      auto c = std::chrono::steady_clock::now();
      desc_s += std::chrono::duration<double>(b - a).count();
      cls_s += std::chrono::duration<double>(c - b).count();
    }
    double desc_us = 1e6 * desc_s / frames, cls_us = 1e6 * cls_s / std::max(1, predictions);
    std::printf("  %-11s train %7.1f ms (%4d PCA dims)   descriptor %6.1f us + classification %6.1f us = %6.3f ms per track per frame\n",
                v.name, train_ms, m.pca.dims(), desc_us, cls_us, (desc_us + cls_us) / 1000);
    report["classifiers"][v.name] = {{"train_ms", train_ms},
                                     {"pca_dims", m.pca.dims()},
                                     {"descriptor_us", desc_us},
                                     {"classification_us", cls_us},
                                     {"per_track_frame_ms", (desc_us + cls_us) / 1000}};
  }
  if (!json_path.empty()) {
    std::ofstream f(json_path);
    f << report.dump(2) << '\n';
  }
  return 0;
}

// A choice (named_enum.hpp): the flag takes its name.
template <NamedEnum E>
void add_choice(CLI::App& sub, const std::string& flag, E& field, const std::string& help) {
  std::map<std::string, E> by_name;
  for (const std::string& n : enum_names<E>()) by_name[n] = *parse_enum<E>(n);
  sub.add_option(flag, field, help)->transform(CLI::CheckedTransformer(by_name));
}

void add_recognition_options(CLI::App& sub, RecognitionArgs& a) {
  using actiond::tools::at_least;
  DescriptorParams& dp = a.dp;
  WindowParams& wp = a.wp;
  sub.footer(
      "(default: the shipped recognition setting; with hog pooling also kelm-blocks, the block kernel\n"
      " without PCA, each block reduced to --block-components)");
  sub.add_option("--train", a.train_n, "training sequences (default 500)")->check(at_least(1));
  sub.add_option("--points", a.points, "points per cloud (default 2000)")->check(at_least(1));
  sub.add_option("--frames", a.frames, "timed frames (default 600)")->check(at_least(1));
  add_choice(sub, "--features", dp.features, "mean|median|kinematic|dmm");
  actiond::tools::add_dims_option(sub, "--grid", {&dp.nx, &dp.ny, &dp.nz}, "NXxNYxNZ: the descriptor grid");
  add_choice(sub, "--facing", dp.facing, "none|cloud");
  sub.add_option("--window", wp.length, "frames per sequence")->check(at_least(1));
  add_choice(sub, "--pooling", wp.pooling, "concat|pyramid|hog");
  actiond::tools::add_dims_option(sub, "--hog", {&wp.hog_cells, &wp.hog_bins},
                                  "CELLSxBINS: hog pooling's layout", 0);
  sub.add_flag_callback(
      "--noocc", [&dp] { dp.occupancy = false; }, "no occupancy value per cell");
  sub.add_flag_callback(
      "--occ", [&dp] { dp.occupancy = true; }, "one more value per cell: its share of the points");
  add_choice(sub, "--split", wp.pyramid_split, "frames|energy: how hog's levels are cut");
  sub.add_option("--pca", a.pca, "at most N PCA components")->check(at_least(0));
  sub.add_option("--test-turns", a.test_turns, "DEG: classify turned copies too (augment_turn_deg)")
      ->check(at_least(0.0));
  sub.add_flag_callback(
      "--profile", [&wp] { wp.hog_profile = true; }, "hog: also the window's motion profile");
  sub.add_option("--block-components", a.block_components, "kelm-blocks: components per block")
      ->check(at_least(0));
  sub.add_option("--json", a.json_path, "also write the figures as JSON");
}

actiond::tools::Register reg("recognition", "voxel descriptor + classification per track per frame",
                             actiond::tools::options_then(add_recognition_options, bench_recognition));

}  // namespace
