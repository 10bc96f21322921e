#pragma once
// Training and testing on labelled clips, shared by actiond-train and actiond-eval. The tools run
// the real pipeline over each clip (app::run_clip) and hand every person's flow cloud to a
// ClipFeatureCollector, which keeps the per-frame descriptors (for several descriptor variants
// at once), so that leave-one-actor-out folds and variant comparisons never rerun the flow.
#include "actiond/flow/flow_cloud.hpp"
#include "actiond/recognition/action_model.hpp"
#include "actiond/recognition/sequence_window.hpp"
#include "actiond/recognition/voxel_descriptor.hpp"

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace actiond::recognition {

class ClipFeatureCollector {
 public:
  explicit ClipFeatureCollector(std::vector<DescriptorParams> variants) : variants_(std::move(variants)) {}
  // One person's flow cloud on one frame (null or empty flow: nothing is added).
  void add(uint32_t track, const flow::FlowCloud* flow);
  // The descriptors of the track seen on the most frames, one FrameDescriptors per variant.
  std::vector<FrameDescriptors> main_track() const;

 private:
  struct Track {
    std::vector<VoxelDescriptor> descriptors;
    std::vector<FrameDescriptors> frames;
  };
  std::vector<DescriptorParams> variants_;
  std::map<uint32_t, Track> tracks_;
};

struct LabelledClip {
  int label = -1;
  std::string actor;
  FrameDescriptors frames;
};

// Trains on the clips' training sequences (WindowParams::train_sampling).
ActionModel train_model(const std::vector<const LabelledClip*>& clips, const std::vector<std::string>& classes,
                        const DescriptorParams& descriptor, const WindowParams& window,
                        const ClassifierParams& classifier, const std::string& trained_on = "");

// Classifies a whole clip: with sliding training, the mean of the scores of every window of the
// clip (sliding_stride apart); otherwise the one test sequence of thesis 6.2.2 (centred window,
// uniform or mixed sampling; interpolation for short clips).
Prediction classify_clip(const ActionModel& model, const FrameDescriptors& frames);

}  // namespace actiond::recognition
