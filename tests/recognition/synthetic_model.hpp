#pragma once
// A small action model trained on synthetic person clouds (synthetic_flow.hpp): `actors`
// "actors" (yaw and phase vary) x the motions still, wave and walk (as many as `classes` names,
// in that order), `frames` frames each.
#include "actiond/recognition/action_model.hpp"
#include "actiond/recognition/sequence_window.hpp"
#include "actiond/recognition/voxel_descriptor.hpp"
#include "synthetic_flow.hpp"
#include "thesis_setting.hpp"

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

namespace actiond::test {

struct SyntheticModelSpec {
  std::vector<std::string> classes = {"standing", "hand_waving", "walking"};  // of still, wave, walk
  int actors = 4;
  int frames = 66;  // 2.2 s: a whole turn of the arm
  int points = 800;
  float yaw0 = 0.f;                            // the first actor's facing
  float yaw_step = 0.7f, phase_step = 0.13f;  // per actor
  float noise = 0.05f;                         // velocity noise, m/s
};

// `sequences`, when given, receives the training sequences (to compare predictions on them).
inline std::shared_ptr<recognition::ActionModel> synthetic_model(const recognition::RecognitionParams& params,
                                                                 const SyntheticModelSpec& spec = {},
                                                                 std::vector<Eigen::VectorXf>* sequences = nullptr) {
  using namespace recognition;
  const Motion motions[] = {Motion::still, Motion::wave, Motion::walk};
  auto m = std::make_shared<ActionModel>();
  m->descriptor = params.descriptor;
  m->window = params.window;
  m->classifier_params = params.classifier;
  m->classes = spec.classes;
  std::vector<Eigen::VectorXf> seqs;
  std::vector<int> labels;
  for (int actor = 0; actor < spec.actors; ++actor)
    for (int c = 0; c < int(std::min<size_t>(3, spec.classes.size())); ++c) {
      VoxelDescriptor d(params.descriptor);
      FrameDescriptors clip;
      for (int f = 0; f < spec.frames; ++f) {
        PersonPose pose;
        pose.motion = motions[c];
        pose.yaw = spec.yaw0 + spec.yaw_step * float(actor);
        pose.phase = float(f) / 30.f + spec.phase_step * float(actor);
        pose.noise = spec.noise;
        pose.points = spec.points;
        Eigen::VectorXf v;
        if (d.compute(make_person(pose, uint64_t(100 * actor + f)), v)) clip.push_back(v);
      }
      for (auto& s : training_sequences(clip, params.window)) seqs.push_back(s), labels.push_back(c);
    }
  m->train(seqs, labels);
  if (sequences) *sequences = std::move(seqs);
  return m;
}

}  // namespace actiond::test
