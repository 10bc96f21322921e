#pragma once
// One tracked person's 3D optical flow over time (thesis chapter 5): owns the previous cloud, its
// 6-D search index (grid or tree) and its flow, so that each cloud's index is built once and serves
// as the previous one in the next frame. compute() allocates nothing once the buffers have grown to the largest cloud.
#include "actiond/flow/change_detector.hpp"
#include "actiond/flow/color_point_tree.hpp"
#include "actiond/flow/correspondence.hpp"
#include "actiond/flow/correspondence_rejector.hpp"
#include "actiond/flow/flow_cloud.hpp"
#include "actiond/flow/flow_stats.hpp"
#include "actiond/flow/params.hpp"

#include <array>
#include <vector>

namespace actiond::flow {

enum class FlowReference { Absolute, Centroid, Median };
// "absolute", "centroid" or "median"; anything else is an InputError naming the value.
FlowReference parse_flow_reference(const std::string& name);

class PersonFlow {
 public:
  // Throws InputError on an unknown matching, colour space or reference name.
  explicit PersonFlow(const FlowParams& params = {});
  PersonFlow(const PersonFlow&) = delete;
  PersonFlow& operator=(const PersonFlow&) = delete;

  // The flow from the previous cloud to `cloud` (the person in the current frame, unorganised,
  // metres), taken at time `t` seconds. The first call, or a call with t - t_prev outside
  // (0, max_dt], gives a flow with no defined vector (stats.has_previous = false).
  FlowStats compute(const PointCloud& cloud, double t);
  // The annotated cloud of the last compute (valid until the next compute).
  const FlowCloud& flow() const { return flows_[cur_]; }
  // The last compute's correspondences that were kept (cur indices into flow().points).
  const std::vector<Correspondence>& correspondences() const { return corr_; }
  // The cloud the last flow came from (the previous frame's), for drawing correspondences.
  const PointCloud& previous_cloud() const { return flows_[1 - cur_].points; }
  double last_time() const { return t_prev_; }
  void reset() { has_prev_ = false; }
  // Room in every buffer for clouds of up to `points` points and search grids of up to `cells`
  // cells (SceneFlow keeps all its tracks at the largest cloud and box seen, so that none of
  // them allocates when it reaches that size).
  void reserve(size_t points, size_t cells);
  size_t grid_cells() const { return grids_[cur_].cells(); }  // of the last compute

 private:
  FlowParams params_;
  MatchMode mode_;
  ColorSpace space_;
  FlowReference reference_;
  bool predict_ = true;
  bool grid_ = true;  // search: ColorPointGrid, else ColorPointTree
  // Double buffers: slot cur_ is the current frame, 1 - cur_ the previous one.
  std::array<FlowCloud, 2> flows_;
  std::array<ColorPointGrid, 2> grids_;
  std::array<ColorPointTree, 2> trees_;
  std::array<VoxelHash, 2> occupancy_;
  int cur_ = 0;
  bool has_prev_ = false;
  double t_prev_ = 0;
  std::vector<Correspondence> corr_;
  MatchScratch match_scratch_;
  std::vector<uint8_t> changed_;
  std::vector<float> scratch_;
  CorrespondenceRejector rejector_;
};

}  // namespace actiond::flow
