#pragma once
// Training and testing on labelled clips, shared by actiond-train and actiond-eval. The tools run
// the real pipeline over each clip (app::run_clip) and hand every person's flow cloud to a
// ClipFeatureCollector, which keeps the per-frame descriptors (for several descriptor variants
// at once), so that leave-one-actor-out folds and variant comparisons never rerun the flow.
//
// Continuous scenes (their truth labels every frame of every person) train the model too: each
// track's descriptors carry the truth label of their frame, and the training windows are the
// sliding windows of the track (SceneWindows). A window whose frames all have one label is a
// sample of that action; a window that straddles two actions has no single label: it is left
// out, or (SceneWindows::transition) made a sample of a "transition" class that the recogniser
// never turns into a segment, so that windows between two actions stop voting for either.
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
  // One person's flow cloud on one frame (null or empty flow: nothing is added). `label` is
  // the frame's class for per-frame labelled data (continuous scenes; -1 = unknown).
  void add(uint32_t track, const flow::FlowCloud* flow, int label = -1);
  // The descriptors of the track seen on the most frames, one FrameDescriptors per variant.
  std::vector<FrameDescriptors> main_track() const;
  struct Track {
    std::vector<VoxelDescriptor> descriptors;
    std::vector<FrameDescriptors> frames;
    std::vector<std::vector<int>> labels;  // per variant, per descriptor frame
  };
  const std::map<uint32_t, Track>& tracks() const { return tracks_; }

 private:
  std::vector<DescriptorParams> variants_;
  std::map<uint32_t, Track> tracks_;
};

// The descriptors training computes per frame: `d` itself, then (augment_turn_deg > 0) `d` with the
// axes turned by + and - that angle. More training views of each clip: the people in a training
// set never face the camera in every way a new person does.
std::vector<DescriptorParams> training_views(const DescriptorParams& d, const ClassifierParams& c);
// The views recognition classifies (ActionModel::predict over views): the training views with
// test_turns, else `d` alone.
std::vector<DescriptorParams> test_views(const DescriptorParams& d, const ClassifierParams& c);

struct LabelledClip {
  int label = -1;  // the clip's class (isolated clips)
  std::string actor;
  bool augmented = false;  // a turned copy (training_views): trains, is never tested, is not saved
  FrameDescriptors frames;
  // Continuous scenes: the class of each frame (-1 = unknown: no window over it is used); when
  // not empty, it replaces `label` and the windows follow SceneWindows.
  std::vector<int> frame_labels;
};

// How a per-frame labelled track becomes training windows (sliding windows of
// WindowParams::length frames).
struct SceneWindows {
  int transition = -1;  // class of windows with two labels; -1 = leave them out
  int stride = 0;       // frames between windows (0 = WindowParams::sliding_stride); scenes are long
};
// The windows of one labelled track and their classes.
void scene_sequences(const LabelledClip& clip, const WindowParams& window, const SceneWindows& how,
                     std::vector<Eigen::VectorXf>& sequences, std::vector<int>& labels);

// Trains on the clips' training sequences (WindowParams::train_sampling).
ActionModel train_model(const std::vector<const LabelledClip*>& clips, const std::vector<std::string>& classes,
                        const DescriptorParams& descriptor, const WindowParams& window,
                        const ClassifierParams& classifier, const std::string& trained_on = "",
                        const SceneWindows& scene_windows = {});

// A features file (actiond-train --features-out): the class names and every clip's per-frame
// descriptors and labels, so that models can be retrained and compared without the pipeline.
// Binary, native byte order, for this machine's tools only. load_features throws InputError when
// the file is not one, is truncated, or was computed with other descriptor parameters.
void save_features(const std::string& path, const std::vector<std::string>& classes, const DescriptorParams& params,
                   const std::vector<LabelledClip>& data);
std::vector<LabelledClip> load_features(const std::string& path, std::vector<std::string>& classes,
                                        const DescriptorParams& params);

// Classifies a whole clip: with sliding training, the mean of the scores of every window of the
// clip (sliding_stride apart); otherwise the one test sequence of thesis 6.2.2 (centred window,
// uniform or mixed sampling; interpolation for short clips). `turned`: the clip's descriptors in
// its other test_views (test_turns), whose scores are averaged in.
Prediction classify_clip(const ActionModel& model, const FrameDescriptors& frames,
                         const std::vector<const FrameDescriptors*>& turned = {});

}  // namespace actiond::recognition
