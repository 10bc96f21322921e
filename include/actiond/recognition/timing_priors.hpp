#pragma once
// What the decoder knows of time (action_decoder.hpp): per class, how long its segments last, and
// which action follows which. actiond-train learns them from the per-frame truth of the training
// scenes (the same tracks whose windows train the classifier), so a retrained model carries the
// timing of its own classes; a model without scenes, or a file written before this existed, gets
// the fallback (every class: short 15 frames, mean 90 frames, any action as likely next).
//
// Durations are in frames of the training scenes (30 fps in the synthetic world), as the rest
// of the recogniser counts frames (window.length, lag_frames).
#include <nlohmann/json_fwd.hpp>

#include <vector>

namespace actiond::recognition {

struct TimingPriors {
  static constexpr double kFallbackShort = 15, kFallbackMean = 90;

  std::vector<double> short_frames;  // per class: the 10th percentile of its segments' lengths
  std::vector<double> mean_frames;   // per class: their mean length
  // next[a][b]: how likely segment b follows segment a (rows sum to 1, diagonal 0).
  std::vector<std::vector<double>> next;
  bool learned = false;  // false: the fallback

  // The fallback for `classes` classes.
  static TimingPriors fallback(int classes);
  // From per-frame label sequences (one per track; -1 = unknown, bridged when both sides agree;
  // below -1: a boundary that is no class, so the run beside it is whole, not cut by the track).
  // Classes never seen keep the fallback; `transition` (or -1) is the model's class of windows
  // between two actions, absent from any truth: its segments last about `transition_frames`, it
  // may follow any action and be followed by any.
  static TimingPriors learn(const std::vector<const std::vector<int>*>& tracks, int classes, int transition,
                            int transition_frames);

  nlohmann::json json() const;
  // Throws InputError naming the field when `j` is not a timing section for `classes` classes.
  static TimingPriors from_json(const nlohmann::json& j, int classes);
};

}  // namespace actiond::recognition
