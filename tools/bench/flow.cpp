// actiond-bench flow: matching + flow + rejection for one person cloud (PersonFlow::compute) at
// several cloud sizes, on one core, with the allocations made inside compute() per frame. The clouds are a person-sized textured surface (front half of
// a torso cylinder, a head, an arm that swings) so that the tree depth and the match radius see
// what they see on real people.
#include "actiond/core/clock.hpp"
#include "actiond/flow/person_flow.hpp"
#include "bench/alloc_counter.hpp"
#include "bench/svg_plot.hpp"
#include "common/subcommands.hpp"

#include <nlohmann/json.hpp>

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace {

using actiond::PointCloud;

// n points on a standing person (z up, metres); `phase` swings the right arm. Colour is a
// smooth texture of position (stripes) plus noise, as on clothing.
PointCloud person_cloud(size_t n, double phase, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::normal_distribution<float> noise(0.f, 0.002f);
  PointCloud c;
  c.reserve(n);
  const float arm = float(0.6 * std::sin(phase));
  for (size_t i = 0; i < n; ++i) {
    float x, y, z;
    const float pick = u(rng);
    if (pick < 0.7f) {  // torso + legs: front half of an elliptic cylinder
      const float a = float(M_PI) * u(rng);
      x = 0.2f * std::cos(a), y = 2.f - 0.12f * std::sin(a), z = 1.45f * u(rng);
    } else if (pick < 0.8f) {  // head
      const float a = float(M_PI) * u(rng);
      x = 0.09f * std::cos(a), y = 2.f - 0.1f * std::sin(a), z = 1.5f + 0.22f * u(rng);
    } else {  // right arm, swinging about the shoulder in the x-z plane
      const float s = 0.65f * u(rng), a = float(M_PI) * u(rng);
      const float ox = 0.04f * std::cos(a), oy = -0.04f * std::sin(a);
      x = 0.26f + ox + s * std::sin(arm), y = 2.f + oy, z = 1.4f - s * std::cos(arm);
    }
    const float stripe = 0.5f + 0.5f * std::sin(40.f * z + 10.f * x);
    const auto ch = [&](float base) { return uint8_t(std::clamp(base * 255.f + 20.f * (u(rng) - 0.5f), 0.f, 255.f)); };
    c.push_back(x + noise(rng), y + noise(rng), z + noise(rng), ch(0.2f + 0.6f * stripe), ch(0.3f), ch(0.8f - 0.5f * stripe));
  }
  return c;
}

// CPU time of this thread: on a shared machine wall time includes other processes' turns.
int64_t thread_cpu_ns() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

struct Figures {
  double median_us, p99_us, cpu_median_us, cpu_p99_us, mean_kept, allocs_per_frame;
};

Figures time_compute(const actiond::flow::FlowParams& params, size_t n, int frames) {
  actiond::flow::PersonFlow pf(params);
  std::vector<PointCloud> clouds;
  for (int k = 0; k < 8; ++k) clouds.push_back(person_cloud(n, 0.15 * k, 100 + unsigned(k)));
  const double dt = 1.0 / 30;
  for (int k = 0; k < 8; ++k) pf.compute(clouds[size_t(k)], k * dt);  // warm-up
  std::vector<double> us, cpu;
  us.reserve(size_t(frames)), cpu.reserve(size_t(frames));
  double kept = 0;
  long allocations = 0;
  for (int f = 0; f < frames; ++f) {
    const PointCloud& c = clouds[size_t(f % 8)];
    if (f % 8 == 0) pf.reset();  // the arm swings back: restart instead of one jump
    const int64_t t0 = actiond::monotonic_ns(), c0 = thread_cpu_ns();
    actiond::bench::AllocCount count;
    const auto s = pf.compute(c, (8 + f) * dt);
    allocations += count.count();
    cpu.push_back((thread_cpu_ns() - c0) * 1e-3);
    us.push_back((actiond::monotonic_ns() - t0) * 1e-3);
    kept += double(s.kept());
  }
  std::sort(us.begin(), us.end());
  std::sort(cpu.begin(), cpu.end());
  const size_t p99 = std::min(us.size() - 1, size_t(0.99 * double(us.size())));
  return {us[us.size() / 2], us[p99], cpu[cpu.size() / 2], cpu[p99], kept / frames,
          double(allocations) / frames};
}

struct FlowArgs {
  std::string json_path, svg_path, only;
  int frames = 400;
};

int bench_flow(const FlowArgs& a) {
  const std::string &json_path = a.json_path, &svg_path = a.svg_path, &only = a.only;
  const int frames = std::max(10, a.frames);
  struct Config {
    const char* name;
    actiond::flow::FlowParams params;
  };
  std::vector<Config> configs;
  actiond::flow::FlowParams p;  // shipped defaults
  configs.push_back({"default", p});
  p.match.matching = "one_way";
  configs.push_back({"one_way", p});
  p = {};
  p.rejection.enabled = false;
  configs.push_back({"no_rejection", p});
  p = {};
  p.match.color_space = "hsv";
  configs.push_back({"hsv", p});
  p = {};
  p.match.search = "kdtree";
  configs.push_back({"kdtree", p});
  // The grid's cell: only speed depends on it (the default is grid_6cm).
  for (const auto& [name, cell] : {std::pair{"grid_3cm", 0.03}, std::pair{"grid_4cm", 0.04}, std::pair{"grid_8cm", 0.08}}) {
    p = {};
    p.match.grid_cell = cell;
    configs.push_back({name, p});
  }
  nlohmann::json out = nlohmann::json::array();
  std::vector<actiond::bench::PlotSeries> plot{{"median", {}}, {"p99", {}}};
  std::printf("PersonFlow::compute (match + flow + rejection), one core, %d frames per row\n", frames);
  std::printf("allocs/frame: operator new%s calls inside compute(), after 8 warm-up frames\n",
              actiond::bench::alloc_counter_counts_malloc() ? " and malloc" : " (malloc not counted under ASan)");
  std::printf("%-14s %7s %12s %12s %12s %12s %8s %12s\n", "config", "points", "wall med us", "wall p99 us",
              "cpu med us", "cpu p99 us", "kept", "allocs/frame");
  for (const auto& cfg : configs) {
    if (!only.empty() && only != cfg.name) continue;
    // The default runs every size for the scaling plot; the variants the three of the issue.
    const bool all_sizes = std::string(cfg.name) == "default";
    for (size_t n : {size_t(500), size_t(1000), size_t(2000), size_t(3000), size_t(4000), size_t(5000)}) {
      if (!all_sizes && n != 500 && n != 2000 && n != 5000) continue;
      const Figures f = time_compute(cfg.params, n, frames);
      if (all_sizes) {
        plot[0].points.push_back({double(n), f.cpu_median_us * 1e-3});
        plot[1].points.push_back({double(n), f.cpu_p99_us * 1e-3});
      }
      std::printf("%-14s %7zu %12.1f %12.1f %12.1f %12.1f %8.0f %12.2f\n", cfg.name, n, f.median_us, f.p99_us,
                  f.cpu_median_us, f.cpu_p99_us, f.mean_kept, f.allocs_per_frame);
      out.push_back({{"config", cfg.name}, {"points", n}, {"median_us", f.median_us}, {"p99_us", f.p99_us},
                     {"cpu_median_us", f.cpu_median_us}, {"cpu_p99_us", f.cpu_p99_us}, {"mean_kept", f.mean_kept},
                     {"allocs_per_frame", f.allocs_per_frame}, {"counts_malloc", actiond::bench::alloc_counter_counts_malloc()}});
    }
  }
  if (!json_path.empty()) {
    std::ofstream(json_path) << nlohmann::json{{"bench", "flow"}, {"results", out}}.dump(2) << "\n";
    std::printf("wrote %s\n", json_path.c_str());
  }
  if (!svg_path.empty() && !plot[0].points.empty()) {
    actiond::bench::PlotOptions po;
    po.title = "flow of one person cloud (match + flow + rejection), one core, CPU ms";
    po.x_label = "points per person cloud";
    po.y_label = "ms per frame";
    actiond::bench::write_svg_plot(svg_path, plot, po);
    std::printf("wrote %s\n", svg_path.c_str());
  }
  return 0;
}

void add_flow_options(CLI::App& sub, FlowArgs& a) {
  sub.add_option("--frames", a.frames, "frames per configuration (default 400, at least 10)");
  sub.add_option("--only", a.only, "CONFIG: only this configuration (default, one_way, no_rejection, ...)");
  sub.add_option("--json", a.json_path, "also write the figures as JSON");
  sub.add_option("--svg", a.svg_path, "also plot time against cloud size");
}

actiond::tools::Register reg("flow", "3D optical flow of one person cloud (match + flow + rejection)",
                             actiond::tools::options_then(add_flow_options, bench_flow));

}  // namespace
