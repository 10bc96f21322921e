// actiond-eval flow: the 3D flow against the synthetic ground-truth scene flow.
//
//   actiond-eval flow --manifest DATASET/manifest.json [--clips N] [--frames N] [--sweep]
//                     [--sweep-weights] [--sweep-rejection] [--leaf M] [--matching one_way|reciprocal] [--color-space rgb|hsv]
//                     [--color-weight W] [--no-rejection] [--min-speed V] [--reference R]
//                     [--prediction centroid|none] [--search grid|kdtree] [--grid-cell M] [--sweep-search]
//                     [--json FILE] [--markdown FILE]
//
// Each person is taken from the clip's instance mask and unprojected in the camera frame, where
// the truth lives (Frame::truth.flow, m/s, per pixel), voxel filtered by centroid at the leaf
// size; a point's true velocity is the mean truth of its pixels. Per configuration it reports:
//   EPE     end-point error of the kept vectors, |v - v_true| * dt, cm per frame (median, p90)
//   cover   share of the moving points (|v_true| > 0.1 m/s) that get a vector
//   still   for truly still points (|v_true| < 0.02 m/s): share that gets a vector, and the
//           median speed of those vectors (m/s): false motion
// The truth is the instantaneous velocity at the current frame; the flow is a backward
// difference over dt, so smooth acceleration adds a little to the EPE (the same for all rows).
//   EPE moving  the same on the truly moving points only
// --sweep runs leaf {1, 2, 3} cm x {one_way, reciprocal} x {rgb, hsv} x rejection {off, on};
// --sweep-weights colour weights {0, 0.03, 0.1, 0.3, 1}; --sweep-rejection min_speed {0.1, 0.2,
// 0.3} x min_support {2, 4, 8}; --sweep-reference absolute / centroid / median (with --action A
// to take only the clips of one action); --sweep-search kdtree and grid cells {3, 4, 6, 8} cm (the
// searches are exact: the figures agree up to ties, the time differs). Other options set the
// fixed part of every row. Each row also gives the thread CPU time of PersonFlow::compute per
// person and frame (median, us): on a loaded machine a guide, actiond-bench flow is the figure.
#include "actiond/core/error.hpp"
#include "actiond/flow/masked_cloud.hpp"
#include "actiond/flow/person_flow.hpp"
#include "actiond/io/rgbd_file.hpp"
#include "common/subcommands.hpp"

#include <nlohmann/json.hpp>

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace actiond;

namespace {

struct Config {
  std::string name;
  float leaf = 0.02f;
  flow::FlowParams params;
};

struct Tally {
  std::vector<float> epe_cm;  // per kept vector with truth
  std::vector<float> epe_moving_cm;  // the same on truly moving points
  std::vector<float> still_speed;
  std::vector<float> kept_norm;  // |v| of the kept vectors as the config expresses them
  std::vector<float> compute_us;  // thread CPU time of each compute() with a previous cloud
  size_t moving = 0, moving_covered = 0, still = 0, still_defined = 0, points = 0, kept = 0, pairs = 0;
  // EPE by distance band (1-2, 2-3, 3-4, 4+ m)
  std::vector<float> epe_band[4];
};

float quantile(std::vector<float> v, double q) {
  if (v.empty()) return NAN;
  const size_t k = std::min(v.size() - 1, size_t(q * double(v.size())));
  std::nth_element(v.begin(), v.begin() + long(k), v.end());
  return v[k];
}

int64_t thread_cpu_ns() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

std::string config_name(float leaf, const flow::FlowParams& p) {
  char rej[64] = "raw";
  if (p.rejection.enabled)
    std::snprintf(rej, sizeof rej, "rej %.2f/%d", p.rejection.min_speed, p.rejection.min_support);
  char search[64] = " kdtree";
  if (p.match.search == "grid") std::snprintf(search, sizeof search, " grid%.0f", p.match.grid_cell * 100);
  const flow::MatchParams defaults;
  if (p.match.search == defaults.search && p.match.grid_cell == defaults.grid_cell) search[0] = 0;
  char buf[240];
  std::snprintf(buf, sizeof buf, "%.0fcm %s %s w%.2f %s%s%s%s", leaf * 100, p.match.matching.c_str(),
                p.match.color_space.c_str(), p.match.color_weight, rej,
                p.match.motion_prediction == "none" ? " nopred" : "",
                p.reference == "absolute" ? "" : (" " + p.reference).c_str(), search);
  return buf;
}

// The command line: the fixed part of every row, and which sweep (if any) varies it.
struct FlowEvalArgs {
  std::string manifest, json_path, md_path, action_filter, support;
  int max_clips = 8, max_frames = 1000000;
  bool sweep = false, weights = false, rejection_sweep = false, reference_sweep = false, search_sweep = false;
  Config single;
};

void add_flow_eval_options(CLI::App& app, FlowEvalArgs& o) {
  flow::FlowParams& p = o.single.params;
  app.add_option("--manifest", o.manifest, "a data set written by actiond-synth (with flow truth)")->required();
  app.add_option("--clips", o.max_clips, "at most N clips")->check(actiond::tools::at_least(1));
  app.add_option("--frames", o.max_frames, "at most N frames per clip")->check(actiond::tools::at_least(1));
  app.add_option("--action", o.action_filter, "only the clips of this action");
  app.add_flag("--sweep", o.sweep, "leaf {1,2,3} cm x {one_way, reciprocal} x {rgb, hsv} x rejection {off, on}");
  app.add_flag("--sweep-weights", o.weights, "colour weights {0, 0.03, 0.1, 0.3, 1}");
  app.add_flag("--sweep-rejection", o.rejection_sweep, "min_speed {0.1, 0.2, 0.3} x min_support {2, 4, 8}");
  app.add_flag("--sweep-reference", o.reference_sweep, "reference absolute / centroid / median");
  app.add_flag("--sweep-search", o.search_sweep, "kdtree and grid cells {3, 4, 6, 8} cm");
  app.add_option("--leaf", o.single.leaf, "voxel leaf, metres")->check(actiond::tools::at_least(0.001f));
  app.add_option("--matching", p.match.matching)->check(CLI::IsMember({"one_way", "reciprocal"}));
  app.add_option("--color-space", p.match.color_space)->check(CLI::IsMember({"rgb", "hsv"}));
  app.add_option("--color-weight", p.match.color_weight)->check(actiond::tools::at_least(0.0));
  app.add_flag_callback("--no-rejection", [&p] { p.rejection.enabled = false; }, "keep every correspondence");
  app.add_option("--min-speed", p.rejection.min_speed, "rejection: slowest kept vector, m/s")
      ->check(actiond::tools::at_least(0.0));
  app.add_option("--support", o.support, "rejection: RADIUS:COUNT");
  app.add_option("--reference", p.reference)->check(CLI::IsMember({"absolute", "centroid", "median"}));
  app.add_option("--prediction", p.match.motion_prediction)->check(CLI::IsMember({"centroid", "none"}));
  app.add_option("--search", p.match.search)->check(CLI::IsMember({"grid", "kdtree"}));
  app.add_option("--grid-cell", p.match.grid_cell, "grid search cell, metres")->check(actiond::tools::at_least(0.001));
  app.add_option("--json", o.json_path, "write the rows as JSON");
  app.add_option("--markdown", o.md_path, "write the rows as a markdown table");
}

// The rows to evaluate: the fixed configuration, or the sweep's variations of it.
std::vector<Config> make_configs(const FlowEvalArgs& o) {
  std::vector<Config> configs;
  auto vary = [&](auto&& change) {
    Config c = o.single;
    change(c);
    configs.push_back(c);
  };
  if (o.sweep) {
    for (float leaf : {0.01f, 0.02f, 0.03f})
      for (const char* m : {"one_way", "reciprocal"})
        for (const char* cs : {"rgb", "hsv"})
          for (bool rej : {false, true})
            vary([&](Config& c) {
              c.leaf = leaf, c.params.match.matching = m, c.params.match.color_space = cs;
              c.params.rejection.enabled = rej;
            });
  } else if (o.weights) {
    for (double w : {0.0, 0.03, 0.1, 0.3, 1.0}) vary([&](Config& c) { c.params.match.color_weight = w; });
  } else if (o.reference_sweep) {
    for (const char* r : {"absolute", "centroid", "median"}) vary([&](Config& c) { c.params.reference = r; });
  } else if (o.search_sweep) {
    vary([](Config& c) { c.params.match.search = "kdtree"; });
    for (double cell : {0.03, 0.04, 0.06, 0.08})
      vary([&](Config& c) { c.params.match.search = "grid", c.params.match.grid_cell = cell; });
  } else if (o.rejection_sweep) {
    for (double v : {0.1, 0.2, 0.3})
      for (int n : {2, 4, 8})
        vary([&](Config& c) { c.params.rejection.min_speed = v, c.params.rejection.min_support = n; });
  } else {
    configs.push_back(o.single);
  }
  for (auto& c : configs) {
    c.name = config_name(c.leaf, c.params);
    flow::PersonFlow check(c.params);  // option errors before any work
  }
  return configs;
}

// Scores every configuration on one person of one frame at a time.
struct FlowScorer {
  const std::vector<Config>& configs;
  std::vector<Tally> tally;
  // One PersonFlow per (config, person id), recreated per clip.
  std::map<std::pair<size_t, uint32_t>, std::unique_ptr<flow::PersonFlow>> flows;
  flow::MaskedCloudBuilder builder;
  PointCloud cloud;
  std::vector<uint8_t> mask;
  std::vector<float> truth;  // 3 per point: the mean truth of the point's pixels

  explicit FlowScorer(const std::vector<Config>& c) : configs(c), tally(c.size()) {}

  void build(const Frame& frame, const CameraIntrinsics& k, float leaf) {
    const Annotation& tr = frame.truth;
    builder.build(frame.depth, frame.color, k, mask.data(), leaf, cloud);
    truth.assign(3 * cloud.size(), NAN);
    for (size_t i = 0; i < cloud.size(); ++i) {
      double s[3] = {0, 0, 0};
      int n = 0;
      for (uint32_t q = builder.offsets()[i]; q < builder.offsets()[i + 1]; ++q) {
        const uint32_t pix = builder.pixels()[q];
        if (!std::isfinite(tr.flow[3 * pix])) continue;
        for (int c = 0; c < 3; ++c) s[c] += tr.flow[3 * pix + c];
        ++n;
      }
      if (n)
        for (int c = 0; c < 3; ++c) truth[3 * i + size_t(c)] = float(s[c] / n);
    }
  }

  void score(const flow::FlowStats& st, const flow::FlowCloud& fl, Tally& t) const {
    ++t.pairs;
    t.points += st.points;
    t.kept += st.kept();
    // Compare in the flow's own reference: absolute unless the config subtracts one.
    const Eigen::Vector3f ref(st.reference_velocity[0], st.reference_velocity[1], st.reference_velocity[2]);
    for (size_t i = 0; i < fl.size(); ++i) {
      if (!std::isfinite(truth[3 * i])) continue;
      const Eigen::Vector3f vt(truth[3 * i], truth[3 * i + 1], truth[3 * i + 2]);
      const float ts = vt.norm();
      if (ts > 0.1f) ++t.moving, t.moving_covered += fl.defined[i];
      if (ts < 0.02f) {
        ++t.still;
        if (fl.defined[i]) ++t.still_defined, t.still_speed.push_back((fl.velocity(i) + ref).norm());
      }
      if (!fl.defined[i]) continue;
      const float e = (fl.velocity(i) + ref - vt).norm() * float(st.dt) * 100.f;
      t.epe_cm.push_back(e);
      t.kept_norm.push_back(fl.norm[i]);
      if (ts > 0.1f) t.epe_moving_cm.push_back(e);
      t.epe_band[std::clamp(int(fl.points.z[i]) - 1, 0, 3)].push_back(e);
    }
  }

  void person(const Frame& frame, const CameraIntrinsics& k, uint32_t id) {
    const Annotation& tr = frame.truth;
    const size_t npix = size_t(frame.depth.width) * frame.depth.height;
    mask.assign(npix, 0);
    size_t count = 0;
    for (size_t p = 0; p < npix; ++p) count += (mask[p] = tr.instance[p] == id);
    if (count < 50) return;
    float built_leaf = -1;  // configs grouped by leaf: the cloud is built once per leaf
    for (size_t ci = 0; ci < configs.size(); ++ci) {
      const Config& cfg = configs[ci];
      if (cfg.leaf != built_leaf) build(frame, k, built_leaf = cfg.leaf);
      auto& pf = flows[{ci, id}];
      if (!pf) pf = std::make_unique<flow::PersonFlow>(cfg.params);
      const int64_t c0 = thread_cpu_ns();
      const flow::FlowStats st = pf->compute(cloud, frame.seconds());
      const int64_t c1 = thread_cpu_ns();
      if (!st.has_previous) continue;
      tally[ci].compute_us.push_back(float(c1 - c0) * 1e-3f);
      score(st, pf->flow(), tally[ci]);
    }
  }
};

// Runs every clip of the manifest (up to the limits) through the scorer; returns the clip count.
int score_clips(const FlowEvalArgs& o, FlowScorer& scorer) {
  const nlohmann::json mj = nlohmann::json::parse(std::ifstream(o.manifest), nullptr, false);
  if (mj.is_discarded() || !mj.contains("clips") || !mj["clips"].is_array())
    throw InputError(o.manifest + ": expected JSON with a \"clips\" array");
  const fs::path base = fs::path(o.manifest).parent_path();
  Frame frame;
  int clips = 0;
  for (const auto& clip : mj["clips"]) {
    if (clips >= o.max_clips) break;
    if (!o.action_filter.empty() && clip.value("action", std::string()) != o.action_filter) continue;
    const fs::path path = base / clip.value("path", std::string());
    io::RgbdReader reader(path.string());
    const CameraIntrinsics k = reader.header().intrinsics;
    scorer.flows.clear();
    ++clips;
    std::fprintf(stderr, "clip %d: %s (%s, %zu frames)\n", clips, path.filename().c_str(),
                 clip.value("action", std::string("?")).c_str(), reader.frame_count());
    for (size_t f = 0; f < reader.frame_count() && int(f) < o.max_frames; ++f) {
      reader.read(f, frame);
      const size_t npix = size_t(frame.depth.width) * frame.depth.height;
      if (frame.truth.instance.size() != npix || frame.truth.flow.size() != 3 * npix) continue;
      for (const auto& person : frame.truth.people) scorer.person(frame, k, person.id);
    }
  }
  if (clips == 0) throw InputError(o.manifest + ": no clips");
  return clips;
}

// One row per configuration: printed, and as markdown and JSON when asked.
void report(const FlowEvalArgs& o, const std::vector<Config>& configs, const std::vector<Tally>& tally, int clips) {
  nlohmann::json out = nlohmann::json::array();
  std::string md =
      "| config | points/person | kept | EPE median cm | EPE p90 cm | EPE moving median / p90 cm | moving covered | "
      "still with vector | still median m/s | EPE med 1-2 / 2-3 / 3-4 m |\n|---|---|---|---|---|---|---|---|---|---|\n";
  std::printf("%-36s %6s %6s %6s %6s %13s %7s %7s %7s   %s\n", "config", "pts", "kept", "EPE50", "EPE90", "EPEmov50/90",
              "cover", "still%", "still50", "EPE50 by 1-2/2-3/3-4 m");
  for (size_t ci = 0; ci < configs.size(); ++ci) {
    const Tally& t = tally[ci];
    const Config& c = configs[ci];
    const double pts = t.pairs ? double(t.points) / double(t.pairs) : 0, kept = t.pairs ? double(t.kept) / double(t.pairs) : 0;
    const float e50 = quantile(t.epe_cm, 0.5), e90 = quantile(t.epe_cm, 0.9);
    const float m50 = quantile(t.epe_moving_cm, 0.5), m90 = quantile(t.epe_moving_cm, 0.9);
    const double cover = t.moving ? double(t.moving_covered) / double(t.moving) : NAN;
    const double still = t.still ? double(t.still_defined) / double(t.still) : NAN;
    const float s50 = quantile(t.still_speed, 0.5), n50 = quantile(t.kept_norm, 0.5), us50 = quantile(t.compute_us, 0.5);
    const float b[4] = {quantile(t.epe_band[0], 0.5), quantile(t.epe_band[1], 0.5), quantile(t.epe_band[2], 0.5),
                        quantile(t.epe_band[3], 0.5)};
    std::printf("%-36s %6.0f %6.0f %6.2f %6.2f %6.2f/%6.2f %6.1f%% %6.1f%% %7.3f   %.2f / %.2f / %.2f\n", c.name.c_str(),
                pts, kept, e50, e90, m50, m90, 100 * cover, 100 * still, s50, b[0], b[1], b[2]);
    std::printf("%-36s median |v| of kept vectors (as expressed) %.3f m/s; compute %.0f us/person (CPU median)\n", "",
                n50, us50);
    char row[400];
    std::snprintf(row, sizeof row,
                  "| %s | %.0f | %.0f | %.2f | %.2f | %.2f / %.2f | %.1f %% | %.1f %% | %.3f | %.2f / %.2f / %.2f |\n",
                  c.name.c_str(), pts, kept, e50, e90, m50, m90, 100 * cover, 100 * still, s50, b[0], b[1], b[2]);
    md += row;
    const flow::FlowParams& p = c.params;
    out.push_back({{"config", c.name}, {"leaf", c.leaf}, {"matching", p.match.matching},
                   {"color_space", p.match.color_space}, {"color_weight", p.match.color_weight},
                   {"rejection", p.rejection.enabled}, {"reference", p.reference}, {"pairs", t.pairs},
                   {"points_per_person", pts}, {"kept_per_person", kept}, {"epe_median_cm", e50}, {"epe_p90_cm", e90},
                   {"epe_moving_median_cm", m50}, {"epe_moving_p90_cm", m90}, {"moving_covered", cover},
                   {"still_with_vector", still}, {"still_median_speed", s50}, {"kept_median_norm", n50},
                   {"search", p.match.search}, {"grid_cell", p.match.grid_cell}, {"compute_cpu_median_us", us50},
                   {"epe_median_by_band_cm", {b[0], b[1], b[2], b[3]}}});
  }
  std::printf("%d clips\n", clips);
  if (!o.json_path.empty())
    std::ofstream(o.json_path) << nlohmann::json{{"manifest", o.manifest}, {"clips", clips}, {"results", out}}.dump(2)
                               << "\n";
  if (!o.md_path.empty()) std::ofstream(o.md_path) << md;
}

int eval_flow(const FlowEvalArgs& args) {
  FlowEvalArgs o = args;
  if (!o.support.empty()) {
    const auto c = o.support.find(':');
    auto& r = o.single.params.rejection;
    if (c == std::string::npos || !CLI::detail::lexical_cast(o.support.substr(0, c), r.support_radius) ||
        !CLI::detail::lexical_cast(o.support.substr(c + 1), r.min_support))
      throw InputError("--support: expected RADIUS:COUNT, got " + o.support);
  }
  const std::vector<Config> configs = make_configs(o);
  FlowScorer scorer(configs);
  const int clips = score_clips(o, scorer);
  report(o, configs, scorer.tally, clips);
  return 0;
}

actiond::tools::Register reg("flow", "the 3D flow against the synthetic ground-truth scene flow",
                             actiond::tools::options_then(add_flow_eval_options, eval_flow));

}  // namespace
