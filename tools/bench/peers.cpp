// actiond-bench peers: our stages side by side with PCL 1.13 and Open3D 0.16, on the same frames
// in the same run (issue #9). Built only with -DACTIOND_BENCH_PEERS=ON (libpcl-dev,
// libopen3d-dev); the daemon never links them.
//   actiond-bench peers [--people 3] [--frames 30] [--points 2000] [--json FILE]
// Inputs: a synthetic VGA scene with K people (actiond-synth scene, seed 1); per frame the depth
// and colour images and the full organised cloud in the camera frame. Stages:
//   voxel    6 cm grid, centroid + mean colour, from the full VGA depth frame (stride 1), every
//            library building its points from the depth image inside the timed call:
//                                                    ours VoxelFilter depth path (no cloud)
//                                                    | depth -> pcl cloud + pcl::VoxelGrid
//                                                    | depth -> open3d cloud + VoxelDownSample
//   voxel-cloud  the same from the organised cloud already built (conversion not timed):
//                                                    ours VoxelFilter on the cloud
//                                                    | pcl::VoxelGrid | open3d VoxelDownSample
//   ground   plane through the 6 cm voxels:          ours GroundPlane (fresh each frame: RANSAC +
//                                                    least squares) | pcl::SACSegmentation (RANSAC,
//                                                    2 cm, 200 iterations)
//   cluster  Euclidean clusters of the voxels above the floor, tolerance 12 cm:
//                                                    ours Clusterer | pcl::EuclideanClusterExtraction
//                                                    | open3d ClusterDBSCAN (eps 12 cm, 1 point)
//   match    reciprocal nearest neighbours between one person's clouds of consecutive frames:
//                                                    ours (6-D x y z + colour, grid and k-d tree)
//                                                    | pcl CorrespondenceEstimation reciprocal (x y z)
//                                                    | open3d KDTreeFlann k=1 both ways (x y z)
// Times: median of the thread's CPU time per call, one core. The ratio is peer / ours.
#ifdef ACTIOND_BENCH_PEERS

#include "bench/bench_util.hpp"
#include "common/subcommands.hpp"

#include "actiond/core/error.hpp"
#include "actiond/flow/correspondence.hpp"
#include "actiond/io/rgbd_file.hpp"
#include "actiond/io/source_uri.hpp"
#include "actiond/perception/perception_stage.hpp"
#include "actiond/sim/recording.hpp"

#include <nlohmann/json.hpp>

#include <open3d/geometry/KDTreeFlann.h>
#include <open3d/geometry/PointCloud.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>
#include <pcl/registration/correspondence_estimation.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace actiond::bench;

using namespace actiond;
namespace fs = std::filesystem;

// Median CPU ms of `f` over `reps` calls.
double time_ms(const std::function<void()>& f, int reps = 5) {
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    const double c0 = thread_cpu_s();
    f();
    t.push_back(1e3 * (thread_cpu_s() - c0));
  }
  return percentile(t, 0.5);
}

pcl::PointCloud<pcl::PointXYZRGB>::Ptr to_pcl(const PointCloud& c) {
  auto out = pcl::make_shared<pcl::PointCloud<pcl::PointXYZRGB>>();
  out->reserve(c.size());
  for (size_t i = 0; i < c.size(); ++i) {
    if (!std::isfinite(c.z[i])) continue;
    pcl::PointXYZRGB p;
    p.x = c.x[i], p.y = c.y[i], p.z = c.z[i], p.r = c.r[i], p.g = c.g[i], p.b = c.b[i];
    out->push_back(p);
  }
  return out;
}
std::shared_ptr<open3d::geometry::PointCloud> to_o3d(const PointCloud& c) {
  auto out = std::make_shared<open3d::geometry::PointCloud>();
  out->points_.reserve(c.size()), out->colors_.reserve(c.size());
  for (size_t i = 0; i < c.size(); ++i) {
    if (!std::isfinite(c.z[i])) continue;
    out->points_.emplace_back(c.x[i], c.y[i], c.z[i]);
    out->colors_.emplace_back(c.r[i] / 255.0, c.g[i] / 255.0, c.b[i] / 255.0);
  }
  return out;
}

// The valid pixels of the builder's cloud unprojected from the depth image, the way a user of
// the library builds its input from a camera frame (as CloudBuilder does: ray tables).
pcl::PointCloud<pcl::PointXYZRGB>::Ptr pcl_from_depth(const Frame& f, const perception::CloudBuilder& b) {
  auto out = pcl::make_shared<pcl::PointCloud<pcl::PointXYZRGB>>();
  const auto raw = b.raw_range(f.depth.unit_m);
  out->reserve(f.depth.data.size());
  for (int r = 0; r < f.depth.height; ++r)
    for (int c = 0; c < f.depth.width; ++c) {
      const size_t i = size_t(r) * f.depth.width + c;
      const uint32_t d = f.depth.data[i];
      if (d < raw.min || d > raw.max) continue;
      pcl::PointXYZRGB p;
      p.z = float(d) * f.depth.unit_m, p.x = b.ray_x()[size_t(c)] * p.z, p.y = b.ray_y()[size_t(r)] * p.z;
      if (!f.color.empty())
        p.r = f.color.data[3 * i], p.g = f.color.data[3 * i + 1], p.b = f.color.data[3 * i + 2];
      out->push_back(p);
    }
  return out;
}
std::shared_ptr<open3d::geometry::PointCloud> o3d_from_depth(const Frame& f,
                                                             const perception::CloudBuilder& b) {
  auto out = std::make_shared<open3d::geometry::PointCloud>();
  const auto raw = b.raw_range(f.depth.unit_m);
  out->points_.reserve(f.depth.data.size()), out->colors_.reserve(f.depth.data.size());
  for (int r = 0; r < f.depth.height; ++r)
    for (int c = 0; c < f.depth.width; ++c) {
      const size_t i = size_t(r) * f.depth.width + c;
      const uint32_t d = f.depth.data[i];
      if (d < raw.min || d > raw.max) continue;
      const float z = float(d) * f.depth.unit_m;
      out->points_.emplace_back(b.ray_x()[size_t(c)] * z, b.ray_y()[size_t(r)] * z, z);
      if (!f.color.empty())
        out->colors_.emplace_back(f.color.data[3 * i] / 255.0, f.color.data[3 * i + 1] / 255.0,
                                  f.color.data[3 * i + 2] / 255.0);
    }
  return out;
}

struct Row {
  std::string stage, detail;
  double ours = 0, pcl = 0, o3d = 0;  // ms; 0 = not applicable
};

struct PeersArgs {
  int people = 3, frames = 30;
  std::string json_path;
};

using Times = std::map<std::string, std::vector<double>>;  // "stage/lib" -> per-frame ms

// voxel, from the depth frame: every library builds its points inside the timed call; voxel-cloud:
// from the organised cloud (ours) and the same points converted (peers), untimed.
void time_voxel(const Frame& f, const perception::CloudBuilder& builder, const PointCloud& cloud, float leaf,
                perception::VoxelFilter& ours_voxel, perception::VoxelFilter& ours_cloud_voxel, Times& t) {
  t["voxel/ours"].push_back(time_ms([&] { ours_voxel.filter(f, builder, 1); }));
  pcl::PointCloud<pcl::PointXYZRGB> pv;
  t["voxel/pcl"].push_back(time_ms([&] {
    pcl::VoxelGrid<pcl::PointXYZRGB> vg;
    vg.setInputCloud(pcl_from_depth(f, builder));
    vg.setLeafSize(leaf, leaf, leaf);
    vg.filter(pv);
  }));
  t["voxel/open3d"].push_back(time_ms([&] { o3d_from_depth(f, builder)->VoxelDownSample(leaf); }));
  t["voxel-cloud/ours"].push_back(time_ms([&] { ours_cloud_voxel.filter(cloud, 1); }));
  auto pc = to_pcl(cloud);
  pcl::VoxelGrid<pcl::PointXYZRGB> vg;
  vg.setInputCloud(pc);
  vg.setLeafSize(leaf, leaf, leaf);
  t["voxel-cloud/pcl"].push_back(time_ms([&] { vg.filter(pv); }));
  auto oc = to_o3d(cloud);
  t["voxel-cloud/open3d"].push_back(time_ms([&] { oc->VoxelDownSample(leaf); }));
}

// ground: the same 6 cm voxels
void time_ground(const PointCloud& vox, const perception::PerceptionParams& pp, Times& t) {
  t["ground/ours"].push_back(time_ms([&] {
    perception::GroundPlane g(pp.ground);
    g.update(vox);
  }));
  auto pvox = to_pcl(vox);
  pcl::SACSegmentation<pcl::PointXYZRGB> sac;
  sac.setModelType(pcl::SACMODEL_PLANE), sac.setMethodType(pcl::SAC_RANSAC);
  sac.setDistanceThreshold(0.02), sac.setMaxIterations(200), sac.setOptimizeCoefficients(true);
  sac.setInputCloud(pvox);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coeff;
  t["ground/pcl"].push_back(time_ms([&] { sac.segment(inliers, coeff); }));
}

// The voxels above the floor, in the ground frame.
PointCloud above_floor(const PointCloud& vox, const perception::PerceptionStage& stage,
                       const perception::PerceptionParams& pp) {
  PointCloud ground_vox;
  perception::transform_cloud(vox, stage.ground_frame().camera_to_ground, ground_vox);
  PointCloud above;
  for (size_t i = 0; i < ground_vox.size(); ++i)
    if (ground_vox.z[i] > pp.cluster.min_height && ground_vox.z[i] < pp.cluster.max_height) {
      above.resize(above.size() + 1);
      above.set(above.size() - 1, ground_vox.x[i], ground_vox.y[i], ground_vox.z[i], ground_vox.r[i],
                ground_vox.g[i], ground_vox.b[i]);
    }
  above.width = int(above.size()), above.height = 1;
  return above;
}

// cluster: the voxels above the floor
void time_cluster(const PointCloud& above, const perception::PerceptionParams& pp, Times& t) {
  const double tol = pp.cluster.tolerance_leaves * pp.voxel.detection_leaf;
  perception::Clusterer clusterer(pp.cluster, pp.voxel.detection_leaf);
  t["cluster/ours"].push_back(time_ms([&] { clusterer.cluster(above); }));
  auto pabove = to_pcl(above);
  t["cluster/pcl"].push_back(time_ms([&] {
    auto tree = pcl::make_shared<pcl::search::KdTree<pcl::PointXYZRGB>>();
    tree->setInputCloud(pabove);
    pcl::EuclideanClusterExtraction<pcl::PointXYZRGB> ec;
    ec.setClusterTolerance(tol), ec.setMinClusterSize(pp.cluster.min_points);
    ec.setMaxClusterSize(pp.cluster.max_points), ec.setSearchMethod(tree), ec.setInputCloud(pabove);
    std::vector<pcl::PointIndices> out;
    ec.extract(out);
  }));
  auto oabove = to_o3d(above);
  t["cluster/open3d"].push_back(time_ms([&] { oabove->ClusterDBSCAN(tol, 1, false); }, 3));
}

// match: one person's cloud against the previous frame's
void time_match(const PointCloud& prev_person, const PointCloud& person, Times& t) {
  flow::MatchScratch scratch;
  std::vector<flow::Correspondence> corr;
  flow::ColorPointGrid gp(0.06f), gc(0.06f);
  t["match/ours-grid"].push_back(time_ms([&] {
    gp.build(prev_person, flow::ColorSpace::Rgb, 0.3f);
    gc.build(person, flow::ColorSpace::Rgb, 0.3f);
    flow::estimate_correspondences(gp, gc, flow::MatchMode::Reciprocal, 0.1f, nullptr, scratch, corr);
  }));
  flow::ColorPointTree tp, tc;
  t["match/ours-kdtree"].push_back(time_ms([&] {
    tp.build(prev_person, flow::ColorSpace::Rgb, 0.3f);
    tc.build(person, flow::ColorSpace::Rgb, 0.3f);
    flow::estimate_correspondences(tp, tc, flow::MatchMode::Reciprocal, 0.1f, nullptr, scratch, corr);
  }));
  auto a = to_pcl(prev_person), b = to_pcl(person);
  t["match/pcl"].push_back(time_ms([&] {
    pcl::registration::CorrespondenceEstimation<pcl::PointXYZRGB, pcl::PointXYZRGB> est;
    est.setInputSource(b), est.setInputTarget(a);
    pcl::Correspondences out;
    est.determineReciprocalCorrespondences(out, 0.1);
  }));
  auto oa = to_o3d(prev_person), ob = to_o3d(person);
  t["match/open3d"].push_back(time_ms([&] {
    open3d::geometry::KDTreeFlann ta(*oa), tb(*ob);
    std::vector<int> idx(1), back(1);
    std::vector<double> d2(1);
    int kept = 0;
    for (size_t i = 0; i < ob->points_.size(); ++i) {
      if (ta.SearchKNN(ob->points_[i], 1, idx, d2) < 1 || d2[0] > 0.01) continue;
      if (tb.SearchKNN(oa->points_[size_t(idx[0])], 1, back, d2) == 1 && size_t(back[0]) == i) ++kept;
    }
    (void)kept;
  }));
}

std::vector<Row> rows_of(Times& t) {
  return {
      {"voxel", "6 cm, VGA depth frame -> voxels", percentile(t["voxel/ours"], 0.5),
       percentile(t["voxel/pcl"], 0.5), percentile(t["voxel/open3d"], 0.5)},
      {"voxel-cloud", "6 cm, from the VGA cloud", percentile(t["voxel-cloud/ours"], 0.5),
       percentile(t["voxel-cloud/pcl"], 0.5), percentile(t["voxel-cloud/open3d"], 0.5)},
      {"ground", "plane of the voxels", percentile(t["ground/ours"], 0.5), percentile(t["ground/pcl"], 0.5),
       0},
      {"cluster", "12 cm, voxels above floor", percentile(t["cluster/ours"], 0.5),
       percentile(t["cluster/pcl"], 0.5), percentile(t["cluster/open3d"], 0.5)},
      {"match", "reciprocal NN, ours = grid", percentile(t["match/ours-grid"], 0.5),
       percentile(t["match/pcl"], 0.5), percentile(t["match/open3d"], 0.5)},
      {"match-kdtree", "reciprocal NN, ours = k-d tree", percentile(t["match/ours-kdtree"], 0.5),
       percentile(t["match/pcl"], 0.5), percentile(t["match/open3d"], 0.5)},
  };
}

// Prints the table; the figures as JSON.
nlohmann::json print_rows(const std::vector<Row>& rows) {
  std::printf("%-13s %-32s %9s %9s %9s %8s %8s\n", "stage", "", "ours", "PCL", "Open3D", "PCL/us", "O3D/us");
  nlohmann::json out;
  for (const Row& r : rows) {
    std::printf("%-13s %-32s %9.3f %9.3f %9s %8.1f %8s\n", r.stage.c_str(), r.detail.c_str(), r.ours, r.pcl,
                r.o3d > 0 ? std::to_string(r.o3d).substr(0, 7).c_str() : "-", r.ours > 0 ? r.pcl / r.ours : 0,
                r.o3d > 0 && r.ours > 0 ? std::to_string(r.o3d / r.ours).substr(0, 5).c_str() : "-");
    out["stages"][r.stage] = {{"ours_ms", r.ours},
                              {"pcl_ms", r.pcl},
                              {"open3d_ms", r.o3d},
                              {"pcl_ratio", r.ours > 0 ? r.pcl / r.ours : 0},
                              {"open3d_ratio", r.ours > 0 ? r.o3d / r.ours : 0}};
  }
  return out;
}

// The scene of `people` (made once in the temp folder).
fs::path peers_scene(int people) {
  const fs::path dir = fs::temp_directory_path() / "actiond-bench-peers";
  fs::create_directories(dir);
  const fs::path scene = dir / ("scene_p" + std::to_string(people) + ".rgbd");
  if (!fs::exists(scene)) {
    sim::SceneOptions o;
    o.people = people, o.seconds = 4, o.seed = 1, o.flow_truth = false, o.out = scene.string();
    sim::write_scene(o);
  }
  return scene;
}

int bench_peers(const PeersArgs& a) {
  const int people = a.people, frames = a.frames;
  auto source = io::open_source(io::parse_source_uri(peers_scene(people).string()), {});
  const perception::PerceptionParams pp;
  perception::PerceptionStage stage(source->intrinsics(), pp);
  perception::CloudBuilder builder(source->intrinsics(), pp.cloud);  // stride 1: the full frame
  // Kept across frames, as in the daemon (their tables are sized once).
  perception::VoxelFilter ours_voxel(pp.voxel.detection_leaf), ours_cloud_voxel(pp.voxel.detection_leaf);

  Times t;
  std::vector<double> voxels_n, above_n, person_n;
  Frame f;
  PointCloud prev_person;
  for (int n = 0; n < frames + 30 && source->next(f) == io::ReadStatus::Frame; ++n) {
    stage.process(f);                            // the 6 cm voxels, the ground frame and the person clouds
    if (n < 30) continue;                        // let the ground plane and the tracks settle
    const PointCloud& cloud = builder.build(f);  // the whole frame (the stage builds people's boxes only)
    time_voxel(f, builder, cloud, float(pp.voxel.detection_leaf), ours_voxel, ours_cloud_voxel, t);
    const PointCloud& vox = ours_voxel.grid().cloud;
    voxels_n.push_back(double(vox.size()));
    time_ground(vox, pp, t);
    const PointCloud above = above_floor(vox, stage, pp);
    above_n.push_back(double(above.size()));
    time_cluster(above, pp, t);
    if (stage.detections().empty()) continue;
    // match: the first detection's person cloud against the previous frame's
    const PointCloud& person = stage.detections()[0].cloud;
    if (prev_person.size() > 100 && person.size() > 100) {
      person_n.push_back(double(person.size()));
      time_match(prev_person, person, t);
    }
    prev_person = person;
  }

  std::printf(
      "peers: %d people, %d frames; medians of CPU ms per call; cloud %d x %d, voxels %.0f, above floor "
      "%.0f, "
      "person %.0f points\n",
      people, frames, source->intrinsics().width, source->intrinsics().height, percentile(voxels_n, 0.5),
      percentile(above_n, 0.5), percentile(person_n, 0.5));
  const nlohmann::json out = print_rows(rows_of(t));
  if (!a.json_path.empty()) std::ofstream(a.json_path) << out.dump(2) << "\n";
  return 0;
}

void add_peers_options(CLI::App& sub, PeersArgs& a) {
  sub.add_option("--people", a.people, "people in the scene (default 3)")->check(actiond::tools::at_least(0));
  sub.add_option("--frames", a.frames, "timed frames (default 30)")->check(actiond::tools::at_least(1));
  sub.add_option("--json", a.json_path, "also write the figures as JSON");
}

const actiond::tools::Register reg("peers", "our stages beside PCL 1.13 and Open3D 0.16 on the same frames",
                                   actiond::tools::options_then(add_peers_options, bench_peers));

}  // namespace

#endif  // ACTIOND_BENCH_PEERS
