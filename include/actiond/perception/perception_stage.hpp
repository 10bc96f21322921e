#pragma once
// The perception stage of one frame, wired: VoxelFilter -> GroundPlane -> BackgroundModel ->
// Clusterer -> CloudBuilder -> PeopleDetector (DESIGN.md, "The way a frame travels"). It only
// wires the boxes and owns their buffers; each box can be used on its own.
#include "actiond/core/camera_intrinsics.hpp"
#include "actiond/core/frame.hpp"
#include "actiond/perception/background_model.hpp"
#include "actiond/perception/cloud_builder.hpp"
#include "actiond/perception/clusterer.hpp"
#include "actiond/perception/ground_plane.hpp"
#include "actiond/perception/people_detector.hpp"
#include "actiond/perception/voxel_filter.hpp"

#include <span>
#include <vector>

namespace actiond::perception {

class PerceptionStage {
 public:
  // The cloud is built at full resolution (params.cloud.stride is ignored: the person clouds
  // need every pixel); params.cloud's region and depth limits apply.
  PerceptionStage(const CameraIntrinsics& intrinsics, const PerceptionParams& params = {});

  // Detects the people of `frame`; `track_hints` as in PeopleDetector::detect. When no floor is
  // known (ground().found() is false) there are no detections: the caller falls back to
  // image_up_frame() and, e.g., person masks.
  const std::vector<Detection>& process(const Frame& frame,
                                        std::span<const Eigen::Vector2f> track_hints = {});

  // Full resolution, but computed only inside the clusters' image boxes (NaN elsewhere): the
  // points the person clouds are cut from.
  const PointCloud& cloud() const { return builder_.cloud(); }
  const VoxelGrid& voxels() const { return voxel_filter_.grid(); }
  const PointCloud& ground_voxels() const { return ground_voxels_; }
  const Clusters& clusters() const { return clusterer_.clusters(); }
  const GroundPlane& ground() const { return ground_; }
  const GroundFrame& ground_frame() const { return frame_; }
  const std::vector<Detection>& detections() const { return *last_; }  // of the last process()
  int stride() const { return stride_; }  // the detection stride in use
  // The learned empty room (params.background); the stage classifies with it before clustering
  // and teaches it each frame, outside the people detected.
  const BackgroundModel& background() const { return background_; }
  BackgroundModel& background() { return background_; }

 private:
  PerceptionParams params_;
  int stride_;  // detection_stride(params, intrinsics)
  CloudBuilder builder_;
  BackgroundModel background_;
  VoxelFilter voxel_filter_;
  GroundPlane ground_;
  GroundFrame frame_;
  PointCloud ground_voxels_;
  Clusterer clusterer_;
  PeopleDetector detector_;
  std::vector<ImageBox> boxes_;
  std::vector<Detection> none_;
  const std::vector<Detection>* last_ = &none_;
};

// The detection stride in use: params.voxel.detection_stride, or for 0 (auto) the largest
// stride s with s * max_depth / f <= detection_leaf (f the smaller focal length in pixels): the
// samples of a surface at the far limit are then at most a voxel apart. A VGA Kinect (f 525) at
// 8 m and 6 cm gets 3, a QVGA one 1.
int detection_stride(const PerceptionParams& params, const CameraIntrinsics& intrinsics);

// The cloud rectangle of each cluster: the bounding box of its voxels' sources, each source
// standing for the stride x stride block of points it starts (as the detector reads them).
void cluster_image_boxes(const VoxelGrid& voxels, const Clusters& clusters, int cloud_width, int stride,
                         std::vector<ImageBox>& out);

// Rigid transform of every point (NaN stays NaN); `out` keeps its capacity.
void transform_cloud(const PointCloud& in, const Eigen::Isometry3f& t, PointCloud& out);

}  // namespace actiond::perception
