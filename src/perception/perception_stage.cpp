#include "actiond/perception/perception_stage.hpp"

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

PerceptionStage::PerceptionStage(const CameraIntrinsics& intrinsics, const PerceptionParams& params)
    : params_(params),
      builder_(intrinsics, full_resolution(params.cloud)),
      voxel_filter_(params.voxel.detection_leaf),
      ground_(params.ground),
      clusterer_(params.cluster, params.voxel.detection_leaf),
      detector_(params) {}

const std::vector<Detection>& PerceptionStage::process(const Frame& frame,
                                                       std::span<const Eigen::Vector2f> track_hints) {
  const PointCloud& cloud = builder_.build(frame);
  // The detection grid straight from the depth image (the same grid as from `cloud`, faster).
  const VoxelGrid& grid = voxel_filter_.filter(frame, builder_, params_.voxel.detection_stride);
  ground_.update(grid.cloud);
  frame_ = ground_.frame();
  last_ = &none_;
  if (!ground_.found()) return none_;
  transform_cloud(grid.cloud, frame_.camera_to_ground, ground_voxels_);
  const Clusters& clusters = clusterer_.cluster(ground_voxels_);
  last_ = &detector_.detect(cloud, grid, ground_voxels_, clusters, frame_.camera_to_ground,
                            params_.voxel.detection_stride, track_hints);
  return *last_;
}

}  // namespace actiond::perception
