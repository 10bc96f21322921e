// actiond-bench detect: people detection and tracking per frame, on one core.
//   actiond-bench detect [--people 1,2,3,4,5,6] [--frames N] [--stride S] [--input FILE.rgbd] [--json FILE]
// (--stride: the detection grid's pixel stride instead of the default perception.voxel.detection_stride, 0 = auto)
// Without --input it renders its own VGA scenes (a room: floor, back wall, a table; K people
// walking, Kinect-like noise; tests/perception/depth_scene.hpp) and times every stage:
// cloud (depth to the organised cloud at full resolution, inside the clusters' image boxes only,
// after clustering, as PerceptionStage does it), voxel (6 cm grid at the detection stride, straight from the
// depth image), ground (plane update and transform), cluster, people (head
// sub-clustering, merging, person clouds at 2 cm), track.
// Figures: median and p99 of the thread's CPU time per frame and per stage (what the code costs,
// also on a loaded machine), and of the wall time for the total; allocations per frame and per
// stage in the second (timed) pass, when every buffer has been warmed (issue #9: none expected).
#include "bench/alloc_counter.hpp"
#include "bench/bench_util.hpp"
#include "common/subcommands.hpp"

#include "../tests/perception/depth_scene.hpp"
#include "actiond/core/error.hpp"
#include "actiond/io/rgbd_file.hpp"
#include "actiond/perception/perception_stage.hpp"
#include "actiond/tracking/tracker.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace {

using namespace actiond::bench;

using namespace actiond;
using Clock = std::chrono::steady_clock;

// K people walking in a room for `frames` frames at 30 fps.
std::vector<Frame> render_scene(int people, int frames, uint32_t seed) {
  const CameraIntrinsics k;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> ux(-1.4f, 1.4f), uy(2.6f, 5.4f), ua(0, 6.2832f), uh(1.6f, 1.9f);
  struct Walker {
    Eigen::Vector2f p, v;
    float h;
    test::Rgb shirt;
  };
  std::vector<Walker> w;
  while (int(w.size()) < people) {
    Walker c{{ux(rng), uy(rng)},
             {},
             uh(rng),
             {uint8_t(rng() % 200 + 30), uint8_t(rng() % 200 + 30), uint8_t(rng() % 200 + 30)}};
    bool ok = true;
    for (auto& o : w) ok &= (o.p - c.p).norm() > 0.8f;
    if (!ok) continue;
    const float a = ua(rng);
    c.v = 0.9f * Eigen::Vector2f(std::cos(a), std::sin(a));
    w.push_back(c);
  }
  std::vector<Frame> out;
  for (int i = 0; i < frames; ++i) {
    test::DepthScene s(k, 2.2f, 20.0f);
    s.add_box({-3.5f, 6.5f, 0}, {3.5f, 6.6f, 2.8f}, {200, 200, 190});  // back wall
    s.add_box({-2.6f, 3.0f, 0}, {-1.9f, 4.0f, 0.75f}, {140, 90, 50});  // table
    for (size_t j = 0; j < w.size(); ++j)
      s.add_person(w[j].p.x(), w[j].p.y(), w[j].h, std::atan2(w[j].v.y(), w[j].v.x()), w[j].shirt,
                   {40, 40, 60}, uint16_t(j + 1));
    Frame f = s.render(seed * 1000 + uint32_t(i));
    f.timestamp_ns = int64_t(i) * 33'333'333;
    f.index = uint64_t(i);
    out.push_back(std::move(f));
    for (auto& p : w) {  // walk, bounce at the area's edges
      p.p += p.v / 30.0f;
      if (p.p.x() < -1.5f || p.p.x() > 1.5f) p.v.x() = -p.v.x();
      if (p.p.y() < 2.5f || p.p.y() > 5.5f) p.v.y() = -p.v.y();
    }
  }
  return out;
}

constexpr int kStages = 6;
const char* const kStageNames[kStages] = {"cloud", "voxel", "ground", "cluster", "people", "track"};

struct Timings {
  std::vector<double> cloud, voxel, ground, cluster, people, track, total, cpu;
  std::vector<double> detections, voxels, clustered;
  long allocs[kStages] = {};  // summed over the timed frames
};

Timings run(const std::vector<Frame>& frames, const CameraIntrinsics& k, int stride) {
  perception::PerceptionParams pp;
  if (stride > 0) pp.voxel.detection_stride = stride;
  pp.voxel.detection_stride = perception::detection_stride(pp, k);  // resolve auto (0)
  perception::CloudBuilder builder(k, pp.cloud);
  perception::VoxelFilter voxel(pp.voxel.detection_leaf);
  perception::GroundPlane ground(pp.ground);
  perception::Clusterer clusterer(pp.cluster, pp.voxel.detection_leaf);
  perception::PeopleDetector detector(pp);
  tracking::Tracker tracker;
  PointCloud gv;
  std::vector<perception::ImageBox> boxes;
  Timings t;
  auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  // Two passes: the first warms the buffers (allocation after warm-up is what matters).
  for (int pass = 0; pass < 2; ++pass) {
    ground.reset();
    tracker.reset();
    for (const Frame& f : frames) {
      long allocs[kStages + 1] = {};  // the allocation count before each stage and at the end
      double c[kStages + 1];
      Clock::time_point w0, w1;
      const std::vector<perception::Detection>* dets = nullptr;
      const perception::VoxelGrid* grid = nullptr;
      const perception::Clusters* cl = nullptr;
      {
        AllocCount count;
        c[0] = thread_cpu_s(), allocs[0] = count.count();
        w0 = Clock::now();
        // In the order PerceptionStage runs them: the cloud (full resolution) is built after
        // clustering, only inside the clusters' image boxes. c[] and allocs[] stay in stage order.
        const double v0 = thread_cpu_s();
        const long a0 = count.count();
        grid = &voxel.filter(f, builder, pp.voxel.detection_stride);
        const double v1 = thread_cpu_s();
        const long a1 = count.count();
        ground.update(grid->cloud);
        const perception::GroundFrame gf = ground.frame();
        perception::transform_cloud(grid->cloud, gf.camera_to_ground, gv);
        const double g1 = thread_cpu_s();
        const long ag = count.count();
        cl = &clusterer.cluster(gv);
        const double k1 = thread_cpu_s();
        const long ak = count.count();
        perception::cluster_image_boxes(*grid, *cl, builder.cloud().width, pp.voxel.detection_stride, boxes);
        const PointCloud& cloud = builder.build(f, boxes);
        const double b1 = thread_cpu_s();
        const long ab = count.count();
        c[1] = c[0] + (b1 - k1), allocs[1] = allocs[0] + (ab - ak);     // cloud
        c[2] = c[1] + (v1 - v0), allocs[2] = allocs[1] + (a1 - a0);     // voxel
        c[3] = c[2] + (g1 - v1), allocs[3] = allocs[2] + (ag - a1);     // ground
        c[4] = c[3] + (k1 - g1), allocs[4] = allocs[3] + (ak - ag);     // cluster
        dets = ground.found() ? &detector.detect(cloud, *grid, gv, *cl, gf.camera_to_ground,
                                                 pp.voxel.detection_stride, tracker.hints())
                              : &detector.detections();
        const double p1 = thread_cpu_s();
        const long ap = count.count();
        c[5] = c[4] + (p1 - b1), allocs[5] = allocs[4] + (ap - ab);
        tracker.update(*dets, f.seconds());
        c[6] = c[5] + (thread_cpu_s() - p1), allocs[6] = allocs[5] + (count.count() - ap);
        w1 = Clock::now();
      }
      if (pass == 0) continue;
      for (int s = 0; s < kStages; ++s) t.allocs[s] += allocs[s + 1] - allocs[s];
      t.cloud.push_back((c[1] - c[0]) * 1e3), t.voxel.push_back((c[2] - c[1]) * 1e3);
      t.ground.push_back((c[3] - c[2]) * 1e3), t.cluster.push_back((c[4] - c[3]) * 1e3);
      t.people.push_back((c[5] - c[4]) * 1e3), t.track.push_back((c[6] - c[5]) * 1e3);
      t.total.push_back(ms(w0, w1)), t.cpu.push_back((c[6] - c[0]) * 1e3);
      t.detections.push_back(double(dets->size()));
      t.voxels.push_back(double(grid->size()));
      t.clustered.push_back(double(cl->members.size()));
    }
  }
  return t;
}

nlohmann::json report(const std::string& label, const Timings& t) {
  const double frames = double(std::max<size_t>(1, t.total.size()));
  std::printf(
      "%-10s wall %6.2f ms median, %6.2f p99, cpu %5.2f / %5.2f | cpu per stage: cloud %.2f voxel %.2f "
      "ground %.2f "
      "cluster %.2f people %.2f track %.3f | %.2f detections/frame, %.0f voxels (%.0f in clusters)\n",
      label.c_str(), percentile(t.total, 0.5), percentile(t.total, 0.99), percentile(t.cpu, 0.5),
      percentile(t.cpu, 0.99), percentile(t.cloud, 0.5), percentile(t.voxel, 0.5), percentile(t.ground, 0.5),
      percentile(t.cluster, 0.5), percentile(t.people, 0.5), percentile(t.track, 0.5),
      percentile(t.detections, 0.5), percentile(t.voxels, 0.5), percentile(t.clustered, 0.5));
  std::printf("%-10s allocations per frame:", "");
  for (int s = 0; s < kStages; ++s) std::printf(" %s %.2f", kStageNames[s], double(t.allocs[s]) / frames);
  std::printf("%s\n",
              alloc_counter_counts_malloc() ? "" : " (operator new only: malloc is not counted here)");
  auto stage = [](const std::vector<double>& v) {
    return nlohmann::json{{"median_ms", percentile(v, 0.5)}, {"p99_ms", percentile(v, 0.99)}};
  };
  nlohmann::json allocs;
  for (int s = 0; s < kStages; ++s) allocs[kStageNames[s]] = double(t.allocs[s]) / frames;
  return {{"label", label},
          {"frames", t.total.size()},
          {"total", stage(t.total)},
          {"cpu", stage(t.cpu)},
          {"cloud", stage(t.cloud)},
          {"voxel", stage(t.voxel)},
          {"ground", stage(t.ground)},
          {"cluster", stage(t.cluster)},
          {"people", stage(t.people)},
          {"track", stage(t.track)},
          {"allocations_per_frame", allocs},
          {"detections_median", percentile(t.detections, 0.5)},
          {"voxels_median", percentile(t.voxels, 0.5)},
          {"clustered_voxels_median", percentile(t.clustered, 0.5)}};
}

struct DetectArgs {
  std::vector<int> people{1, 2, 3, 4, 5, 6};
  int frames = 60, stride = 0;
  std::string input, json_out;
};

int bench_detect(const DetectArgs& a) {
  const std::vector<int>& people = a.people;
  const int frames = a.frames, stride = a.stride;
  const std::string &input = a.input, &json_out = a.json_out;
  nlohmann::json out = {{"command", "detect"}, {"runs", nlohmann::json::array()}};
  std::printf("detection + tracking per frame, one core (Release build expected)\n");
  if (!input.empty()) {
    io::RgbdReader reader(input);
    std::vector<Frame> fs(std::min<size_t>(reader.frame_count(), size_t(frames)));
    for (size_t i = 0; i < fs.size(); ++i) reader.read(i, fs[i]);
    out["runs"].push_back(report(input, run(fs, reader.header().intrinsics, stride)));
  } else {
    for (int k : people) {
      const auto fs = render_scene(k, frames, uint32_t(k));
      nlohmann::json r = report(std::to_string(k) + " people", run(fs, CameraIntrinsics{}, stride));
      r["people"] = k;
      out["runs"].push_back(r);
    }
  }
  if (!json_out.empty()) std::ofstream(json_out) << out.dump(2) << "\n";
  return 0;
}

void add_detect_options(CLI::App& sub, DetectArgs& a) {
  sub.add_option("--people", a.people, "LIST: the rendered scenes' numbers of people (default 1,2,3,4,5,6)")
      ->delimiter(',');
  sub.add_option("--frames", a.frames, "frames per scene (default 60)")->check(actiond::tools::at_least(1));
  sub.add_option("--stride", a.stride, "the detection grid's pixel stride (default 0: auto)")
      ->check(actiond::tools::at_least(0));
  sub.add_option("--input", a.input, "FILE.rgbd: time this recording instead of rendered scenes");
  sub.add_option("--json", a.json_out, "also write the figures as JSON");
}

actiond::tools::Register reg("detect", "people detection and tracking per VGA frame (1..6 people)",
                             actiond::tools::options_then(add_detect_options, bench_detect));

}  // namespace
