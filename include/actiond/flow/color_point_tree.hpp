#pragma once
// A k-d tree (nanoflann) over a cloud's 6-D match points: x, y, z and the colour scaled by a
// weight (thesis 5.3.1: "nearest points in terms of both spatial location and colour"). One tree
// is built per person cloud and frame and serves as the previous tree in the next frame.
#include "actiond/core/point_cloud.hpp"
#include "actiond/flow/color_feature.hpp"

#include <nanoflann.hpp>

#include <cstdint>
#include <memory>
#include <vector>

namespace actiond::flow {

class ColorPointTree {
 public:
  static constexpr int kDim = 6;

  ColorPointTree();
  ~ColorPointTree();
  // The nanoflann index keeps a reference to this object's adaptor: not copyable, not movable.
  ColorPointTree(const ColorPointTree&) = delete;
  ColorPointTree& operator=(const ColorPointTree&) = delete;

  // Builds the 6-D points and the index on reused storage. NaN points are not indexed.
  // nanoflann's node pool frees and re-mallocs its 8 KB blocks per build (a few per frame),
  // nothing per point.
  void build(const PointCloud& cloud, ColorSpace space, float color_weight);

  size_t size() const { return n_; }
  // The cloud indices of the valid points, in cloud order.
  const std::vector<uint32_t>& order() const { return indexed_; }
  // The 6-D point of cloud point i.
  const float* feature(size_t i) const { return &features_[i * kDim]; }
  // The nearest indexed point to the 6-D query within sqrt(max_dist2) (6-D metric), or -1.
  // Bounding the search radius prunes most of the tree (and is the matcher's distance limit).
  int32_t nearest(const float* query, float max_dist2, float* dist2 = nullptr) const;

 private:
  struct Adaptor {
    const ColorPointTree* self;
    size_t kdtree_get_point_count() const { return self->indexed_.size(); }
    float kdtree_get_pt(size_t idx, size_t dim) const { return self->features_[self->indexed_[idx] * kDim + dim]; }
    template <class BBox>
    bool kdtree_get_bbox(BBox&) const { return false; }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Adaptor>, Adaptor, kDim, uint32_t>;

  std::vector<float> features_;   // kDim per cloud point (NaN points too, unused)
  std::vector<uint32_t> indexed_;  // cloud indices of the valid points, in tree order
  size_t n_ = 0;
  Adaptor adaptor_{this};
  std::unique_ptr<Tree> tree_;
};

}  // namespace actiond::flow
