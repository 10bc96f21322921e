// actiond-evalflow: the 3D flow against the synthetic ground-truth scene flow.
//
//   actiond-evalflow --manifest DATASET/manifest.json [--clips N] [--frames N] [--sweep]
//                    [--sweep-weights] [--sweep-rejection] [--leaf M] [--matching one_way|reciprocal] [--color-space rgb|hsv]
//                    [--color-weight W] [--no-rejection] [--min-speed V] [--reference R]
//                    [--prediction centroid|none] [--search grid|kdtree] [--grid-cell M] [--sweep-search]
//                    [--json FILE] [--markdown FILE]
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

void usage() {
  std::fprintf(stderr,
               "usage: actiond-evalflow --manifest M [--clips N] [--frames N] [--sweep] [--leaf M] [--matching one_way|reciprocal]\n"
               "       [--color-space rgb|hsv] [--color-weight W] [--no-rejection] [--min-speed V] [--support R:N]\n"
               "       [--reference absolute|centroid|median] [--prediction centroid|none] [--action A] [--json FILE]\n"
               "       [--search grid|kdtree] [--grid-cell M] [--sweep-search] [--markdown FILE]\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> a(argv + 1, argv + argc);
  std::string manifest, json_path, md_path;
  int max_clips = 8, max_frames = 1000000;
  bool sweep = false, weights = false, rejection_sweep = false, reference_sweep = false, search_sweep = false;
  std::string action_filter;
  Config single;
  single.params = {};
  try {
    for (size_t i = 0; i < a.size(); ++i) {
      const auto val = [&]() -> std::string {
        if (i + 1 >= a.size()) throw InputError(a[i] + ": expected a value");
        return a[++i];
      };
      if (a[i] == "--manifest") manifest = val();
      else if (a[i] == "--clips") max_clips = std::stoi(val());
      else if (a[i] == "--frames") max_frames = std::stoi(val());
      else if (a[i] == "--sweep") sweep = true;
      else if (a[i] == "--sweep-weights") weights = true;
      else if (a[i] == "--sweep-rejection") rejection_sweep = true;
      else if (a[i] == "--sweep-reference") reference_sweep = true;
      else if (a[i] == "--sweep-search") search_sweep = true;
      else if (a[i] == "--search") single.params.match.search = val();
      else if (a[i] == "--grid-cell") single.params.match.grid_cell = std::stod(val());
      else if (a[i] == "--action") action_filter = val();
      else if (a[i] == "--leaf") single.leaf = std::stof(val());
      else if (a[i] == "--matching") single.params.match.matching = val();
      else if (a[i] == "--color-space") single.params.match.color_space = val();
      else if (a[i] == "--color-weight") single.params.match.color_weight = std::stod(val());
      else if (a[i] == "--no-rejection") single.params.rejection.enabled = false;
      else if (a[i] == "--min-speed") single.params.rejection.min_speed = std::stod(val());
      else if (a[i] == "--support") {
        const std::string s = val();
        const auto c = s.find(':');
        if (c == std::string::npos) throw InputError("--support: expected RADIUS:COUNT, got " + s);
        single.params.rejection.support_radius = std::stod(s.substr(0, c));
        single.params.rejection.min_support = std::stoi(s.substr(c + 1));
      } else if (a[i] == "--reference") single.params.reference = val();
      else if (a[i] == "--prediction") single.params.match.motion_prediction = val();
      else if (a[i] == "--json") json_path = val();
      else if (a[i] == "--markdown") md_path = val();
      else if (a[i] == "--help") return usage(), 0;
      else throw InputError("unknown option " + a[i]);
    }
    if (manifest.empty()) throw InputError("--manifest is required");

    std::vector<Config> configs;
    if (sweep) {
      for (float leaf : {0.01f, 0.02f, 0.03f})
        for (const char* m : {"one_way", "reciprocal"})
          for (const char* cs : {"rgb", "hsv"})
            for (bool rej : {false, true}) {
              Config c = single;
              c.leaf = leaf, c.params.match.matching = m, c.params.match.color_space = cs;
              c.params.rejection.enabled = rej;
              configs.push_back(c);
            }
    } else if (weights) {
      for (double w : {0.0, 0.03, 0.1, 0.3, 1.0}) {
        Config c = single;
        c.params.match.color_weight = w;
        configs.push_back(c);
      }
    } else if (reference_sweep) {
      for (const char* r : {"absolute", "centroid", "median"}) {
        Config c = single;
        c.params.reference = r;
        configs.push_back(c);
      }
    } else if (search_sweep) {
      Config c = single;
      c.params.match.search = "kdtree";
      configs.push_back(c);
      for (double cell : {0.03, 0.04, 0.06, 0.08}) {
        c.params.match.search = "grid", c.params.match.grid_cell = cell;
        configs.push_back(c);
      }
    } else if (rejection_sweep) {
      for (double v : {0.1, 0.2, 0.3})
        for (int n : {2, 4, 8}) {
          Config c = single;
          c.params.rejection.min_speed = v, c.params.rejection.min_support = n;
          configs.push_back(c);
        }
    } else {
      configs.push_back(single);
    }
    for (auto& c : configs) {
      c.name = config_name(c.leaf, c.params);
      flow::PersonFlow check(c.params);  // option errors before any work
    }

    const nlohmann::json mj = nlohmann::json::parse(std::ifstream(manifest), nullptr, false);
    if (mj.is_discarded() || !mj.contains("clips") || !mj["clips"].is_array())
      throw InputError(manifest + ": expected JSON with a \"clips\" array");
    const fs::path base = fs::path(manifest).parent_path();

    std::vector<Tally> tally(configs.size());
    // One PersonFlow per (config, person id), recreated per clip.
    std::map<std::pair<size_t, uint32_t>, std::unique_ptr<flow::PersonFlow>> flows;
    flow::MaskedCloudBuilder builder;
    PointCloud cloud;
    std::vector<uint8_t> mask;
    std::vector<float> truth;  // 3 per point
    Frame frame;
    int clips = 0;
    for (const auto& clip : mj["clips"]) {
      if (clips >= max_clips) break;
      if (!action_filter.empty() && clip.value("action", std::string()) != action_filter) continue;
      const fs::path path = base / clip.value("path", std::string());
      io::RgbdReader reader(path.string());
      const CameraIntrinsics k = reader.header().intrinsics;
      flows.clear();
      ++clips;
      std::fprintf(stderr, "clip %d: %s (%s, %zu frames)\n", clips, path.filename().c_str(),
                   clip.value("action", std::string("?")).c_str(), reader.frame_count());
      for (size_t f = 0; f < reader.frame_count() && int(f) < max_frames; ++f) {
        reader.read(f, frame);
        const Annotation& tr = frame.truth;
        const size_t npix = size_t(frame.depth.width) * frame.depth.height;
        if (tr.instance.size() != npix || tr.flow.size() != 3 * npix) continue;
        for (const auto& person : tr.people) {
          mask.assign(npix, 0);
          size_t count = 0;
          for (size_t p = 0; p < npix; ++p) count += (mask[p] = tr.instance[p] == person.id);
          if (count < 50) continue;
          // Configs grouped by leaf: build the cloud once per leaf.
          float built_leaf = -1;
          for (size_t ci = 0; ci < configs.size(); ++ci) {
            const Config& cfg = configs[ci];
            if (cfg.leaf != built_leaf) {
              builder.build(frame.depth, frame.color, k, mask.data(), cfg.leaf, cloud);
              built_leaf = cfg.leaf;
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
            auto& pf = flows[{ci, person.id}];
            if (!pf) pf = std::make_unique<flow::PersonFlow>(cfg.params);
            const int64_t c0 = thread_cpu_ns();
            const flow::FlowStats st = pf->compute(cloud, frame.seconds());
            const int64_t c1 = thread_cpu_ns();
            if (!st.has_previous) continue;
            Tally& t = tally[ci];
            t.compute_us.push_back(float(c1 - c0) * 1e-3f);
            ++t.pairs;
            t.points += st.points;
            t.kept += st.kept();
            const flow::FlowCloud& fl = pf->flow();
            for (size_t i = 0; i < fl.size(); ++i) {
              if (!std::isfinite(truth[3 * i])) continue;
              const Eigen::Vector3f vt(truth[3 * i], truth[3 * i + 1], truth[3 * i + 2]);
              const float ts = vt.norm();
              // Compare in the flow's own reference: absolute unless the config subtracts one.
              const Eigen::Vector3f ref(st.reference_velocity[0], st.reference_velocity[1], st.reference_velocity[2]);
              if (ts > 0.1f) ++t.moving, t.moving_covered += fl.defined[i];
              if (ts < 0.02f) {
                ++t.still;
                if (fl.defined[i]) ++t.still_defined, t.still_speed.push_back((fl.velocity(i) + ref).norm());
              }
              if (fl.defined[i]) {
                const float e = (fl.velocity(i) + ref - vt).norm() * float(st.dt) * 100.f;
                t.epe_cm.push_back(e);
                t.kept_norm.push_back(fl.norm[i]);
                if (ts > 0.1f) t.epe_moving_cm.push_back(e);
                const float z = fl.points.z[i];
                t.epe_band[std::clamp(int(z) - 1, 0, 3)].push_back(e);
              }
            }
          }
        }
      }
    }
    if (clips == 0) throw InputError(manifest + ": no clips");

    nlohmann::json out = nlohmann::json::array();
    std::string md =
        "| config | points/person | kept | EPE median cm | EPE p90 cm | EPE moving median / p90 cm | moving covered | "
        "still with vector | still median m/s | EPE med 1-2 / 2-3 / 3-4 m |\n|---|---|---|---|---|---|---|---|---|---|\n";
    std::printf("%-36s %6s %6s %6s %6s %13s %7s %7s %7s   %s\n", "config", "pts", "kept", "EPE50", "EPE90", "EPEmov50/90",
                "cover", "still%", "still50", "EPE50 by 1-2/2-3/3-4 m");
    for (size_t ci = 0; ci < configs.size(); ++ci) {
      const Tally& t = tally[ci];
      const double pts = t.pairs ? double(t.points) / double(t.pairs) : 0, kept = t.pairs ? double(t.kept) / double(t.pairs) : 0;
      const float e50 = quantile(t.epe_cm, 0.5), e90 = quantile(t.epe_cm, 0.9);
      const float m50 = quantile(t.epe_moving_cm, 0.5), m90 = quantile(t.epe_moving_cm, 0.9);
      const double cover = t.moving ? double(t.moving_covered) / double(t.moving) : NAN;
      const double still = t.still ? double(t.still_defined) / double(t.still) : NAN;
      const float s50 = quantile(t.still_speed, 0.5), n50 = quantile(t.kept_norm, 0.5);
      const float b0 = quantile(t.epe_band[0], 0.5), b1 = quantile(t.epe_band[1], 0.5), b2 = quantile(t.epe_band[2], 0.5);
      std::printf("%-36s %6.0f %6.0f %6.2f %6.2f %6.2f/%6.2f %6.1f%% %6.1f%% %7.3f   %.2f / %.2f / %.2f\n",
                  configs[ci].name.c_str(), pts, kept, e50, e90, m50, m90, 100 * cover, 100 * still, s50, b0, b1, b2);
      char row[400];
      std::snprintf(row, sizeof row,
                    "| %s | %.0f | %.0f | %.2f | %.2f | %.2f / %.2f | %.1f %% | %.1f %% | %.3f | %.2f / %.2f / %.2f |\n",
                    configs[ci].name.c_str(), pts, kept, e50, e90, m50, m90, 100 * cover, 100 * still, s50, b0, b1, b2);
      md += row;
      const float us50 = quantile(t.compute_us, 0.5);
      std::printf("%-36s median |v| of kept vectors (as expressed) %.3f m/s; compute %.0f us/person (CPU median)\n", "",
                  n50, us50);
      out.push_back({{"config", configs[ci].name}, {"leaf", configs[ci].leaf},
                     {"matching", configs[ci].params.match.matching}, {"color_space", configs[ci].params.match.color_space},
                     {"color_weight", configs[ci].params.match.color_weight},
                     {"rejection", configs[ci].params.rejection.enabled}, {"reference", configs[ci].params.reference},
                     {"pairs", t.pairs}, {"points_per_person", pts}, {"kept_per_person", kept},
                     {"epe_median_cm", e50}, {"epe_p90_cm", e90},
                     {"epe_moving_median_cm", m50}, {"epe_moving_p90_cm", m90}, {"moving_covered", cover},
                     {"still_with_vector", still}, {"still_median_speed", s50}, {"kept_median_norm", n50},
                     {"search", configs[ci].params.match.search}, {"grid_cell", configs[ci].params.match.grid_cell},
                     {"compute_cpu_median_us", us50},
                     {"epe_median_by_band_cm", {b0, b1, b2, quantile(t.epe_band[3], 0.5)}}});
    }
    std::printf("%d clips\n", clips);
    if (!json_path.empty())
      std::ofstream(json_path) << nlohmann::json{{"manifest", manifest}, {"clips", clips}, {"results", out}}.dump(2) << "\n";
    if (!md_path.empty()) std::ofstream(md_path) << md;
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "actiond-evalflow: %s\n", e.what());
    usage();
    return 2;
  }
}
