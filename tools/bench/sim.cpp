// actiond-bench sim: rendering speed of the synthetic world (VGA frames per second with 1, 3 and
// 6 people, sensor model and ground truth included) and the time to write the thesis-size data set.
#include "actiond/sim/recording.hpp"
#include "actiond/sim/scene_builder.hpp"
#include "actiond/sim/synthetic_camera.hpp"
#include "common/subcommands.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct SimArgs {
  std::string json_path, out_dir = "/tmp/actiond-bench-sim";
  double seconds = 4.0;
  bool dataset = true;
};

int bench_sim(const SimArgs& a) {
  const std::string &json_path = a.json_path, &out_dir = a.out_dir;
  const double seconds = a.seconds;
  const bool dataset = a.dataset;
  nlohmann::json out;
  using namespace actiond::sim;
  std::printf("sim: rendering %.0f s of scene per case (VGA, 30 fps, one core, sensor model and ground truth)\n", seconds);
  for (int people : {1, 3, 6}) {
    ScenePlanner planner(7, people, action_set("thesis6"), actiond::CameraIntrinsics{});
    planner.plan_until(seconds + 1);
    Scene scene = planner.scene();
    scene.duration = seconds;
    SyntheticCamera cam(std::move(scene), SensorParams{}, 7);
    actiond::Frame f;
    cam.next(f);  // warm-up (buffers)
    size_t visible = 0;
    const auto t0 = Clock::now();
    int n = 0;
    while (cam.next(f)) ++n, visible += f.truth.people.size();
    const double s = seconds_since(t0);
    std::printf("  %d people: %5.1f frames/s (%.2f ms/frame, %.1f people in view on average)\n", people, n / s,
                1e3 * s / n, double(visible) / n);
    out["render_vga_fps"][std::to_string(people)] = n / s;
  }
  if (dataset) {
    std::filesystem::remove_all(out_dir);
    DatasetOptions o;
    o.actions = "thesis6";
    o.actors = 6;
    o.reps = 1;
    o.seed = 1;
    o.out = out_dir;
    const auto t0 = Clock::now();
    const WriteSummary sum = write_dataset(o);
    const double s = seconds_since(t0);
    std::printf("  thesis-size data set (6 actions x 6 actors, VGA, .rgbd + manifest): %zu clips, %zu frames in "
                "%.1f s (%.1f frames/s) -> %s\n",
                sum.clips, sum.frames, s, sum.frames / s, out_dir.c_str());
    out["dataset_thesis6_s"] = s;
    out["dataset_thesis6_frames"] = sum.frames;
  }
  if (!json_path.empty()) std::ofstream(json_path) << out.dump(2) << "\n";
  return 0;
}

void add_sim_options(CLI::App& sub, SimArgs& a) {
  sub.add_option("--seconds", a.seconds, "seconds of scene per measurement (default 4)")
      ->check(actiond::tools::at_least(0.0));
  sub.add_flag_callback(
      "--no-dataset", [&a] { a.dataset = false; }, "do not time the thesis-size data set");
  sub.add_option("--out", a.out_dir, "folder for the files written (default /tmp/actiond-bench-sim)");
  sub.add_option("--json", a.json_path, "also write the figures as JSON");
}

actiond::tools::Register reg("sim",
                             "synthetic world: VGA render rate with 1/3/6 people, thesis data set time",
                             actiond::tools::options_then(add_sim_options, bench_sim));

}  // namespace
