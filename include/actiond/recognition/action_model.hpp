#pragma once
// A trained action model: everything needed to reproduce the training descriptors (descriptor
// and window parameters, normalisation, PCA) plus the classifier and the class names.
//
// File format (documented in the README): one JSON object,
//   {"format": "actiond-action-model", "version": 1, "classes": [...],
//    "descriptor": {DescriptorParams}, "window": {WindowParams (pooling, pyramid_levels: since
//    temporal pooling; absent = "concat"; hog_cells, hog_bins, hog_crop: since pooling "hog")}, "classifier_params": {...},
//    "normaliser": {"kind", "mean", "inv_std"}, "pca": {"mean", "components", "variances"},
//    "classifier": {"kind": "nn"|"knn"|"gmm", ...}, "trained_on": "...", "sequences": N,
//    "timing": {TimingPriors: per class short_frames, mean_frames, the next matrix; absent before the
//    decoder: the fallback of timing_priors.hpp}}
// with matrices as {"rows", "cols", "data": [row-major]}. JSON keeps it inspectable and diffable;
// a model of 500 sequences is about 1-2 MB.
#include "actiond/recognition/classifier.hpp"
#include "actiond/recognition/motion_map_hog.hpp"
#include "actiond/recognition/params.hpp"
#include "actiond/recognition/pca.hpp"
#include "actiond/recognition/sequence_normaliser.hpp"
#include "actiond/recognition/timing_priors.hpp"

#include <memory>
#include <span>
#include <string>
#include <vector>

namespace actiond::recognition {

// The class of training windows that straddle two actions (actiond-train --transition): a model
// may have it, the recogniser treats it as "no action" and clip classification ignores it.
inline constexpr const char* kTransitionClass = "transition";

class ActionModel {
 public:
  static constexpr int kVersion = 1;

  DescriptorParams descriptor;
  WindowParams window;
  ClassifierParams classifier_params;
  std::vector<std::string> classes;
  SequenceNormaliser normaliser;
  Pca pca;
  std::unique_ptr<Classifier> classifier;
  std::string trained_on;
  int sequences = 0;
  TimingPriors timing;  // for the decoder: learned from the training scenes, or the fallback

  // Descriptor size x window length: a raw sequence (the rolling window's concatenation).
  int sequence_size() const;
  // What the normaliser, PCA and classifier see: the raw sequence after temporal pooling
  // (WindowParams::pooling; the same as sequence_size() for "concat").
  int feature_size() const;
  // The widths of the feature vector's blocks (MotionMapHog::blocks; one block for the other poolings).
  std::vector<int> feature_blocks() const;
  bool trained() const { return classifier != nullptr; }
  int class_index(const std::string& name) const;

  // Fits normaliser, PCA and classifier on raw sequences (each sequence_size() long).
  void train(const std::vector<Eigen::VectorXf>& sequences, const std::vector<int>& labels);
  // Classifies one raw sequence. Not thread-safe (reuses buffers).
  void predict(const Eigen::VectorXf& sequence, Prediction& out) const;
  // Classifies the same window seen from several views (test_views(): the camera's, then the
  // turned ones of ClassifierParams::test_turns): the mean of the views' class scores.
  void predict(std::span<const Eigen::VectorXf> views, Prediction& out) const;
  // Classifies out.size() windows at once (the tracks of a frame), each seen from `views` views:
  // window b's views are sequences[b * views + v]. One pass over the PCA matrix and (kelm) the
  // training samples for all of them; no allocation once the batch has been this wide.
  void predict(std::span<const Eigen::VectorXf* const> sequences, int views, std::span<Prediction> out) const;

  void save(const std::string& path) const;
  // Throws InputError naming the file and what is wrong (format, version, fields, shapes).
  static ActionModel load(const std::string& path);
  // Throws InputError when the config's descriptor or window section differs from the model's
  // (each differing key with both values), since the model's samples would not be comparable.
  void check_fits(const RecognitionParams& params, const std::string& origin) const;

 private:
  // Temporal pooling of a raw sequence into the feature vector (WindowParams::pooling).
  void pool(const Eigen::VectorXf& sequence, Eigen::VectorXf& out) const;

  mutable Eigen::VectorXf x_, z_;
  // Batched predict: features and projections, a column per window and view (grown only), and
  // the columns' predictions; the single-view calls' pointers.
  mutable std::vector<float> batch_x_, batch_z_;
  mutable std::vector<Prediction> columns_;
  mutable std::vector<const Eigen::VectorXf*> view_ptrs_;
  mutable std::unique_ptr<MotionMapHog> hog_;  // pooling = "hog": its scratch maps
};

}  // namespace actiond::recognition
