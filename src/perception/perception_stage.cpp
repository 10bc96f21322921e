#include "actiond/perception/perception_stage.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>

namespace actiond::perception {

namespace {
CloudParams full_resolution(CloudParams p) {
  p.stride = 1;
  return p;
}
}  // namespace

void transform_cloud(const PointCloud& in, const Eigen::Isometry3f& t, PointCloud& out) {
  out.resize(in.size());
  out.width = in.width, out.height = in.height;
  const Eigen::Matrix3f R = t.linear();
  const Eigen::Vector3f o = t.translation();
  for (size_t i = 0; i < in.size(); ++i) {
    const Eigen::Vector3f p = R * in.point(i) + o;  // NaN propagates
    out.set(i, p.x(), p.y(), p.z(), in.r[i], in.g[i], in.b[i]);
  }
}

void cluster_image_boxes(const VoxelGrid& voxels, const Clusters& clusters, int cloud_width, int stride,
                         std::vector<ImageBox>& out) {
  out.resize(clusters.size());
  const uint32_t width = uint32_t(std::max(1, cloud_width));
  for (size_t c = 0; c < clusters.size(); ++c) {
    ImageBox b{INT32_MAX, INT32_MAX, -1, -1};
    for (uint32_t v : clusters[c])
      for (uint32_t src : voxels.sources(v)) {
        const int row = int(src / width), col = int(src % width);
        b.c0 = std::min(b.c0, col), b.r0 = std::min(b.r0, row);
        b.c1 = std::max(b.c1, col), b.r1 = std::max(b.r1, row);
      }
    b.c1 += stride - 1, b.r1 += stride - 1;  // CloudBuilder clamps to the cloud
    out[c] = b;
  }
}

int detection_stride(const PerceptionParams& params, const CameraIntrinsics& intrinsics) {
  if (params.voxel.detection_stride > 0) return params.voxel.detection_stride;
  const double f = std::min(intrinsics.fx, intrinsics.fy);
  const double s = params.voxel.detection_leaf * f / std::max(params.cloud.max_depth, 0.1);
  return std::clamp(int(s), 1, 8);
}

PerceptionStage::PerceptionStage(const CameraIntrinsics& intrinsics, const PerceptionParams& params)
    : params_(params),
      stride_(detection_stride(params, intrinsics)),
      builder_(intrinsics, full_resolution(params.cloud)),
      background_(params.background, builder_, stride_),
      voxel_filter_(params.voxel.detection_leaf),
      ground_(params.ground),
      clusterer_(params.cluster, params.voxel.detection_leaf),
      detector_(params) {
  boxes_.reserve(64);  // one per cluster: people and furniture (warm capacity, core/headroom.hpp)
}

const std::vector<Detection>& PerceptionStage::process(const Frame& frame,
                                                       std::span<const Eigen::Vector2f> track_hints) {
  // The detection grid straight from the depth image (the same grid as from the cloud, faster).
  const VoxelGrid& grid = voxel_filter_.filter(frame, builder_, stride_);
  ground_.update(grid.cloud);
  frame_ = ground_.frame();
  last_ = &none_;
  if (!ground_.found()) return none_;
  transform_cloud(grid.cloud, frame_.camera_to_ground, ground_voxels_);
  const bool learn = params_.background.enabled;
  if (learn) {
    // Only what stands in front of the learned room is clustered: a voxel all of whose samples
    // are background is left out (NaN), so furniture and walls never become candidates.
    background_.classify(frame);
    for (size_t v = 0; v < grid.size(); ++v) {
      bool fg = false;
      for (uint32_t src : grid.sources(v))
        if (background_.foreground(src)) {
          fg = true;
          break;
        }
      if (!fg) ground_voxels_.z[v] = std::numeric_limits<float>::quiet_NaN();
    }
  }
  const Clusters& clusters = clusterer_.cluster(ground_voxels_);
  cluster_image_boxes(grid, clusters, builder_.cloud().width, stride_, boxes_);
  const PointCloud& cloud = builder_.build(frame, boxes_);
  last_ = &detector_.detect(cloud, grid, ground_voxels_, clusters, frame_.camera_to_ground, stride_,
                            track_hints);
  if (learn) {
    // The room is not learned where a tracked person is: a detection near a track hint (a
    // confirmed or lost track). A detection of no track is a person of one frame at most, or a
    // patch of the room not learned yet that the detector took for one in a noisy frame: kept
    // out of the room's learning, such a patch would never be learned.
    const float r2 = float(params_.detector.track_radius * params_.detector.track_radius);
    for (const Detection& d : *last_) {
      const bool tracked = std::any_of(track_hints.begin(), track_hints.end(), [&](const Eigen::Vector2f& h) {
        return (h - d.centroid.head<2>()).squaredNorm() <= r2;
      });
      if (tracked) background_.cover(d.pixels);
    }
    background_.update(frame, frame.seconds());
  }
  return *last_;
}

}  // namespace actiond::perception
