#pragma once
// Continuous recognition of several people at once: one independent state per track id
// (descriptor, rolling window, global cues, segmenter). The daemon's pipeline calls update()
// once per frame with every track's flow cloud, centroid and box.
//
// Per track and frame: the flow cloud's descriptor joins the rolling window (frames without a
// descriptor, e.g. a track's first frame, are skipped); once the window is full the model
// classifies it; the global cues see the centroid and box on every frame. Fusion ("locomotion",
// documented in the README): the centroid speed decides locomotion, which flow alone confuses
// with limb motion: when the centroid speed (segmenter.locomotion_cue = speed; = label: the global
// cues' label) says walking / jogging / running at segmenter.locomotion_min_kmh or more (sitting down or waving moves the centroid at ~1 km/h,
// which the thesis's 0.2 km/h standing limit calls walking) and the model has a
// class of that name (or, for jogging and running, the next slower locomotion class it has), that
// class is the frame's label with confidence max(classifier score, 0.9); when the speed is
// below segmenter.still_max_kmh (label: the cues report standing or sitting) and the classifier
// says a locomotion class, that
// class is vetoed and the best other class is taken. Fusion "posture" adds, on top of that: the
// centroid's vertical velocity decides between sitting_down and getting_up (lowering faster than
// global_cues.vertical_rate: sitting_down; rising: getting_up), which the flow of a nearly still
// seated person cannot tell apart. Fusion "state" adds the person's posture: while still, a
// seated person (box lower than global_cues.sit_height_fraction of the standing height) is
// sitting down if the last clear vertical motion was down and getting up if it was up, and a
// person standing tall and still does neither (the best other class is taken). Before fusion, the class scores are smoothed over time per
// track (exponential moving average with time constant segmenter.smoothing_s; 0 = off), so one
// odd window does not flip the label. With the model's test_turns, each window is also seen
// turned by +- augment_turn_deg (a descriptor and a rolling window per view) and the views' class
// scores are averaged. A window's label describes the middle of the window, half a window before
// the frame (segmenter.label_time = "window"): segments start and end at those times, and their
// events are emitted at the frame's. A model's transition class (windows between two actions,
// actiond-train --transition) counts as no label. With decoder.type = "hsmm" (the default, and a
// model) the fused class scores drive the ActionDecoder (a fixed-lag decoding with the model's
// TimingPriors), in which the transition class is a state that is no segment; otherwise
// (decoder.type = "counters", or no model) the fused per-frame label drives the segmenter. Either
// emits action_started / action_ended.
#include "actiond/flow/flow_cloud.hpp"
#include "actiond/recognition/action_decoder.hpp"
#include "actiond/recognition/action_model.hpp"
#include "actiond/recognition/action_segmenter.hpp"
#include "actiond/recognition/global_cues.hpp"
#include "actiond/recognition/sequence_window.hpp"
#include "actiond/recognition/voxel_descriptor.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace actiond::recognition {

struct TrackInput {
  uint32_t track = 0;
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();  // ground frame, metres
  Eigen::Vector3f box = Eigen::Vector3f::Zero();       // width, depth, height, metres
  const flow::FlowCloud* flow = nullptr;               // may be null or empty
};

struct ActionEvent {
  std::string type;  // "action_started" | "action_ended"
  uint32_t track = 0;
  std::string action;
  double t = 0;        // seconds (the time passed to update)
  double start_t = 0;  // the action's start
  double duration = 0;  // action_ended: seconds
  float confidence = 0;
};

struct TrackStatus {
  uint32_t track = 0;
  std::string action;        // current segment ("" = none)
  float action_confidence = 0;
  double action_start = 0;
  std::string frame_label;   // this frame's (fused) label ("" = none yet)
  float frame_confidence = 0;
  std::string classifier_label;  // before fusion
  std::string cue_label;     // global cues ("" until the velocity is known)
  float speed_kmh = 0;
  double last_seen = 0;
};

class ActionRecognizer {
 public:
  // `model` may be null: then only the global cues run (and drive the segments).
  ActionRecognizer(const RecognitionParams& params, std::shared_ptr<const ActionModel> model);

  void update(double t, const std::vector<TrackInput>& tracks, std::vector<ActionEvent>& events);
  // Ends every track's current action (end of stream).
  void finish(double t, std::vector<ActionEvent>& events);
  // Current state of each live track, by track id.
  std::vector<TrackStatus> status() const;
  // One live track's state (null when unknown); unlike status(), copies and allocates nothing.
  const TrackStatus* status_of(uint32_t track) const;
  const std::vector<std::string>& labels() const { return labels_; }

 private:
  struct Track {
    // Per view (test_views(): the camera's, then with test_turns the two turned ones).
    std::vector<VoxelDescriptor> descriptors;
    std::vector<RollingWindow> windows;
    GlobalCues cues;
    ActionSegmenter segmenter;
    ActionDecoder decoder;
    TrackStatus status;
    Eigen::VectorXf frame;
    std::vector<Eigen::VectorXf> sequences;  // per view
    Eigen::VectorXf smoothed;  // class scores averaged over time (valid once has_smoothed)
    bool has_smoothed = false;
    double smoothed_t = 0;
    int moved = 0;  // the last clear vertical motion of the centroid: -1 down, +1 up, 0 none yet
    double label_t = 0;  // the time this frame's label describes (scratch of update)
    Eigen::VectorXf observed;  // the decoder's view of this frame: the fused class scores (scratch)
  };
  using Tracks = std::map<uint32_t, Track>;
  Tracks::iterator add_track(uint32_t id);
  static void reserve_points(Track& tr, size_t points);
  void smooth(Track& tr, double t, Prediction& p) const;
  void fuse(Track& tr, Prediction& p) const;
  TimingPriors timing(int classes) const;
  bool decoding() const { return model_ && params_.decoder.type == DecoderType::hsmm; }
  void emit(uint32_t track, const std::vector<SegmentEvent>& seg, std::vector<ActionEvent>& events) const;
  int label_index(const std::string& name) const;

  RecognitionParams params_;
  std::shared_ptr<const ActionModel> model_;
  std::vector<std::string> labels_;  // model classes, then global-cue labels without a model
  int transition_ = -1;              // the model's transition class (kTransitionClass), if any
  Tracks tracks_;
  // Forgotten tracks' map nodes, kept with their buffers for the next new track (a person who
  // leaves and another who enters cost no allocation once the pool has grown), and the state a
  // new track starts from.
  std::vector<Tracks::node_type> spare_;
  std::unique_ptr<Track> fresh_;
  size_t reserved_points_ = 0;  // every track's descriptor has room for clouds this large
  // This frame's inputs: their track states, and which of them classify a full window (in one
  // batch, ActionModel::predict over windows) with their prediction.
  std::vector<Track*> frame_tracks_;
  std::vector<int> frame_batch_;  // per input: its index in the batch, or -1
  std::vector<const Eigen::VectorXf*> batch_sequences_;
  std::vector<Prediction> batch_predictions_;
  std::vector<SegmentEvent> seg_events_;
};

}  // namespace actiond::recognition
