#pragma once
// People among the clusters above the floor: head-based sub-clustering splits people who stand
// close together, fragments of one person are merged, and each person is checked for a
// plausible height, width and vertical extent (after Munaro et al., the detector of thesis 3.1:
// PCL's HeadBasedSubclustering and its 1.3-2.3 m height limits).
//
// Seated and crouching people: the caller passes the floor positions of its confirmed tracks;
// a person within DetectorParams::track_radius of one needs only min_height_near_track (1.0 m),
// so a tracked person who sits down (head 1.0-1.3 m) stays detected, while a new low object
// (a chair, a table) does not become a person.
//
// People lying on the floor (a fall): a headless, low, body-long cluster is a person only next
// to a confirmed track that no upright person takes this frame (take_lying).
//
// People close to the camera with the head above the image: a cluster seen in the top rows of
// the image is cut by the view, not short; its top band stands in for the head (DetectorParams
// cut_*), and the detection is marked truncated (its height is only the visible top).
#include "actiond/core/point_cloud.hpp"
#include "actiond/perception/clusterer.hpp"
#include "actiond/perception/detection.hpp"
#include "actiond/perception/params.hpp"
#include "actiond/perception/voxel_filter.hpp"

#include <Eigen/Geometry>

#include <span>
#include <vector>

namespace actiond::perception {

class PeopleDetector {
 public:
  explicit PeopleDetector(const PerceptionParams& params);

  // cloud:      the organised camera-frame cloud (full image, CloudBuilder with stride 1)
  // voxels:     its detection grid (camera frame) with source indices into `cloud`
  // ground:     the same voxels in the ground frame (same order)
  // clusters:   Clusterer output over `ground`
  // to_ground:  camera -> ground
  // source_stride: the stride the grid was built with (its sources stand for stride x stride
  //             pixel blocks; the person's points are recovered at full resolution)
  // track_hints: floor positions (x, y) of confirmed tracks
  const std::vector<Detection>& detect(const PointCloud& cloud, const VoxelGrid& voxels,
                                       const PointCloud& ground, const Clusters& clusters,
                                       const Eigen::Isometry3f& to_ground, int source_stride,
                                       std::span<const Eigen::Vector2f> track_hints = {});
  const std::vector<Detection>& detections() const { return detections_; }
  // Candidates (sub-clusters) examined in the last call, and how many were people.
  int candidates() const { return candidates_; }

 private:
  struct Segment {
    std::vector<uint32_t> members;  // indices into the ground voxels
    Eigen::AlignedBox3f box;
    Eigen::Vector2f head = Eigen::Vector2f::Zero();
    float top = 0, coverage = 0;
    bool person = false;
    bool cut = false, cut_bottom = false;  // its head is above the image; its feet below it
    bool lying = false;  // a headless cluster shaped like a person lying on the floor
  };
  void split_by_heads(const PointCloud& ground, std::span<const uint32_t> cluster,
                      std::span<const Eigen::Vector2f> hints);
  void add_cut_heads(const PointCloud& ground, std::span<const uint32_t> cluster);
  void measure(const PointCloud& ground, Segment& s, std::span<const Eigen::Vector2f> hints) const;
  float min_height_at(const Eigen::Vector2f& xy, std::span<const Eigen::Vector2f> hints) const;
  bool lies_like_a_person(const Segment& s) const;
  void take_lying(std::span<const Eigen::Vector2f> hints);
  float shoulder_imbalance(int cx, int cy, int w, int h, int ring, float below) const;
  bool within_low_reach(float d2, float z, float head_top) const;
  void fill_detection(const PointCloud& cloud, const VoxelGrid& voxels, const PointCloud& ground,
                      const Segment& s, const Eigen::Isometry3f& to_ground, int stride, Detection& d);

  PerceptionParams params_;
  VoxelFilter flow_filter_;
  std::vector<Segment> segments_;
  size_t used_segments_ = 0;
  std::vector<float> height_map_;
  std::vector<Eigen::Vector4f> heads_;  // x, y, height; w: the shoulders' imbalance, 2 above the image
  std::vector<uint8_t> edge_;            // per ground voxel: seen in the top / bottom rows
  std::vector<uint32_t> top_;
  std::vector<int> group_;
  std::vector<uint32_t> head_of_;
  PointCloud person_points_;
  std::vector<Detection> detections_;
  std::vector<Detection> spare_;  // detections not used this frame, buffers kept
  // The largest person (pixels, flow cloud) and cluster so far: buffer headroom.
  size_t largest_pixels_ = 0, largest_cloud_ = 0, largest_cluster_ = 0;
  int candidates_ = 0;
};

}  // namespace actiond::perception
