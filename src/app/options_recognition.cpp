#include "actiond/app/config.hpp"

namespace actiond::app {

void bind_recognition_options(OptionTable& t, recognition::RecognitionParams& p) {
  t.section("recognition", "Action recognition (thesis chapters 4, 6 and 7)");
  t.add("enabled", p.enabled, "run the flow classifier and the global cues on every track");
  t.add("person_down_s", p.person_down.seconds, 0.1, 600.0,
        "a person lying on the floor this many seconds raises person_down (an alert; person_up ends it)");

  auto& d = p.descriptor;
  t.section("recognition.descriptor", "per-frame descriptor: voxel-grid flow (thesis 6.1) or depth motion maps; must match the model");
  // Up to 96: the depth motion maps (features = dmm, pooling = hog) work on fine maps (2-5 cm cells).
  t.add("nx", d.nx, 1, 96, "cells across the person (lateral axis)");
  t.add("ny", d.ny, 1, 96, "cells along the facing direction");
  t.add("nz", d.nz, 1, 96, "cells up the body");
  t.add("features", d.features, "per cell: mean velocity (3), median velocity (3), or kinematic (15: mean velocity, min/max/mean divergence and curl); "
        "or dmm: depth motion maps (front nx x nz, side ny x nz, top nx x ny; with occupancy also the maps)");
  t.add("occupancy", d.occupancy, "add per cell the fraction of the person's points in it");
  t.add("occupancy_weight", d.occupancy_weight, 0.0, 100.0, "weight of the occupancy values (m/s per unit fraction)");
  t.add("facing", d.facing, "grid axes: ground axes, or turned to the person's estimated facing (view invariance)");
  t.add("min_points", d.min_points, 1, 100000, "fewer valid points: no descriptor for that frame");
  t.add("min_kinematic_points", d.min_kinematic_points, 4, 1000, "points needed for a least-squares velocity gradient");
  t.add("motion_threshold", d.motion_threshold, 0.0, 1.0, "dmm: a map cell's change below this (fraction of the box) is no motion (0 = off)");

  auto& w = p.window;
  t.section("recognition.window", "sequence of frame descriptors (thesis 6.2.2); must match the model");
  t.add("length", w.length, 1, 200, "frames per sequence");
  t.add("train_sampling", w.train_sampling, "training: how a longer clip becomes sequences (Table 6.1, plus sliding windows)");
  t.add("mixed_span", w.mixed_span, 1, 20, "mixed sampling: centred window of this many sequence lengths, sampled uniformly");
  t.add("sliding_stride", w.sliding_stride, 1, 100, "sliding sampling: frames between training windows");
  t.add("normalisation", w.normalisation, "normalisation of the whole sequence vector");
  t.add("pooling", w.pooling, "the window's frames concatenated (thesis), a temporal pyramid of their means, "
        "or (features = dmm) gradient histograms of the window's depth motion maps (DMM-HOG)");
  t.add("pyramid_levels", w.pyramid_levels, 1, 6, "pyramid and hog pooling: levels (1 + 2 + 4 parts for 3)");
  t.add("hog_cells", w.hog_cells, 1, 64, "hog pooling: each map's crop is cut into this many x this many cells");
  t.add("hog_bins", w.hog_bins, 0, 36, "hog pooling: orientation bins per cell (0 = the cells' mean motion, a resized map)");
  t.add("hog_crop", w.hog_crop, "hog pooling: crop each view to its bounding box of motion over the window, or keep the box");
  t.add("pyramid_split", w.pyramid_split, "hog pooling: a level's parts hold equal numbers of frames, or equal shares of the "
        "window's motion (aligns the phases of an action done at another pace)");
  t.add("hog_profile", w.hog_profile, "hog pooling: also each part's motion profile (the views' shares of its motion, "
        "its share of the frames), which the unit-length histograms leave out");

  auto& c = p.classifier;
  t.section("recognition.classifier", "classifier fitted by actiond-train (the model file records what was used)");
  t.add("type", c.type, "nearest neighbour, distance-weighted k-NN, a Gaussian mixture per class, linear discriminants, collaborative representation, one-vs-rest linear SVMs, or kernel ridge regression (kernel ELM)");
  t.add("metric", c.metric, "nn/knn distance (Mahalanobis uses a shrunk covariance after PCA)");
  t.add("k", c.k, 1, 100, "knn: neighbours that vote");
  t.add("pca_variance", c.pca_variance, 0.0, 1.0, "PCA keeps this fraction of the variance (0 = no PCA)");
  t.add("pca_max_components", c.pca_max_components, 1, 4096, "PCA: at most this many components");
  t.add("mahalanobis_shrinkage", c.mahalanobis_shrinkage, 0.0, 1.0, "covariance shrinkage towards a scaled identity (mahalanobis metric and lda)");
  t.add("gmm_components", c.gmm_components, 1, 32, "gmm: Gaussians per class");
  t.add("gmm_covariance", c.gmm_covariance, "gmm: covariance form");
  t.add("gmm_regularisation", c.gmm_regularisation, 0.0, 10.0, "gmm: variance floor relative to the mean variance");
  t.add("gmm_iterations", c.gmm_iterations, 1, 1000, "gmm: EM iterations");
  t.add("seed", c.seed, 0, 1 << 30, "gmm: seed of the k-means++ initialisation");
  t.add("crc_lambda", c.crc_lambda, 1e-6, 100.0, "crc: l2 regularisation of the collaborative code (a training sample has unit energy)");
  t.add("svm_c", c.svm_c, 1e-6, 1e6, "svm: cost of a margin violation (larger: fits the training windows more closely)");
  t.add("svm_iterations", c.svm_iterations, 1, 100000, "svm: at most this many passes of dual coordinate descent");
  t.add("kelm_c", c.kelm_c, 1e-6, 1e9, "kelm: cost of the regression's errors (larger: fits the training windows more closely)");
  t.add("kelm_gamma", c.kelm_gamma, 1e-6, 1e6, "kelm: Gaussian kernel width, relative to the mean squared distance between training samples");
  t.add("kelm_kernel", c.kelm_kernel, "kelm: one Gaussian kernel over the whole vector, or the mean of one per block of the "
        "hog pooling (each part's maps, the profile), each on its own scale (needs pca_variance = 0)");
  t.add("kelm_block_components", c.kelm_block_components, 1, 4096,
        "kelm blocks: each block's distances over its first this many principal components (fewer values than this: all)");
  t.add("augment_turn_deg", c.augment_turn_deg, 0.0, 60.0, "training: each clip also enters turned by +- this many degrees "
        "about the vertical (views the camera did not see; 0 = off)");
  t.add("test_turns", c.test_turns, "recognition also classifies each window turned by +- augment_turn_deg and "
        "averages the three views' scores (about three times the recognition time per person)");

  auto& s = p.segmenter;
  t.section("recognition.segmenter", "continuous recognition: per-frame predictions to action events");
  t.add("agree_frames", s.agree_frames, 1, 1000, "consecutive confident agreeing frames that start an action");
  t.add("min_confidence", s.min_confidence, 0.0, 1.0, "predictions below this confidence count as no label");
  t.add("release_frames", s.release_frames, 1, 1000, "frames without the current action before it ends");
  t.add("track_timeout_s", s.track_timeout_s, 0.0, 60.0, "a track unseen this long ends its action");
  t.add("fusion", s.fusion,
        "combine with the global cues: off; locomotion (centroid speed decides locomotion classes); posture "
        "(locomotion, and vertical velocity decides sitting_down vs getting_up); state (posture, and while still: "
        "seated -> the last vertical motion decides, standing tall -> neither)");
  t.add("smoothing_s", s.smoothing_s, 0.0, 10.0, "time constant of the class-score average per track (0 = off)");
  t.add("label_time", s.label_time,
        "the time a window's label describes, where segments start and end: window (the middle of the window, half "
        "a window before the frame) or frame (the newest frame); events are emitted at the frame either way");
  t.add("start_from", s.start_from,
        "where a new action's segment starts: run (its first agreeing frame), argmax (where its label became the best "
        "class, confident or not) or gap (argmax, and across the frames without a label before it); never before "
        "the previous action's end");
  t.add("locomotion_min_kmh", s.locomotion_min_kmh, 0.0, 100.0,
        "fusion: the global cues' locomotion label overrides the classifier only at this centroid speed or more");
  t.add("locomotion_cue", s.locomotion_cue,
        "fusion: what says a person walks or stands still: the global cues' label, or the centroid speed alone "
        "(locomotion_min_kmh or more: the locomotion class of that speed; below still_max_kmh: no locomotion class)");
  t.add("still_max_kmh", s.still_max_kmh, 0.0, 100.0,
        "fusion with locomotion_cue = speed: below this centroid speed a person is still (no locomotion class)");

  auto& dc = p.decoder;
  t.section("recognition.decoder", "continuous recognition: the per-frame class scores decoded with a model of time "
            "(durations and which action follows which, learned by actiond-train from the training scenes)");
  t.add("type", dc.type, "hsmm (fixed-lag Viterbi over chains of states, one chain per class: a minimum length, then "
        "a geometric tail) or counters (the segmenter's agree / release frames)");
  t.add("lag_frames", dc.lag_frames, 0, 300, "hsmm: a frame's label is final this many frames later (action_started "
        "comes this many frames after the decoded start)");
  t.add("min_fraction", dc.min_fraction, 0.0, 10.0, "hsmm: a segment lasts at least this fraction of its class's short "
        "length (10th percentile of the training segments' lengths)");
  t.add("max_min_frames", dc.max_min_frames, 1, 1000, "hsmm: a segment's minimum length is at most this many frames");
  t.add("emission_weight", dc.emission_weight, 0.01, 100.0, "hsmm: weight of the per-frame scores' log against the "
        "durations' and transitions'");
  t.add("bridge_frames", dc.bridge_frames, 0, 1000, "hsmm: at most this many frames of no action (the transition class) "
        "between two stretches of the same action join them into one");

  auto& g = p.global_cues;
  t.section("recognition.global_cues", "rules on centroid speed and box (thesis chapter 4), per second");
  t.add("velocity_search", g.velocity_search, "backward search for the centroid velocity");
  t.add("back_seconds", g.back_seconds, 0.01, 10.0, "seconds to look back for the velocity");
  t.add("back_frames", g.back_frames, 1, 1000, "frames to look back for the velocity");
  t.add("standing_max_kmh", g.standing_max_kmh, 0.0, 100.0, "below: standing (thesis 0.2 km/h)");
  t.add("walking_max_kmh", g.walking_max_kmh, 0.0, 100.0, "below: walking (thesis 6 km/h)");
  t.add("jogging_max_kmh", g.jogging_max_kmh, 0.0, 100.0, "below: jogging, above: running (thesis 8 km/h)");
  t.add("vertical_rate", g.vertical_rate, 0.0, 10.0, "m/s of centroid height change that is lowering or rising");
  t.add("sit_height_fraction", g.sit_height_fraction, 0.0, 1.0, "box height below this fraction of the standing height: seated");
  t.add("sit_aspect", g.sit_aspect, 0.0, 10.0,
        "or box height / max(width, depth) below this: seated (only until the track was seen standing)");
  t.add("known_standing_m", g.known_standing_m, 0.0, 3.0,
        "a track whose tallest box reached this height (m) has been seen standing: the aspect rule is off");
  t.add("sit_max_kmh", g.sit_max_kmh, 0.0, 100.0, "horizontal speed above which a person is never taken as seated");
  t.add("hold_s", g.hold_s, 0.0, 10.0, "a new label must hold this long before it is reported (hysteresis)");

  auto& pd = p.person_down;
  t.section("recognition.person_down", "the person_down alert: on the floor is a low box (recognition.person_down_s sets the time)");
  t.add("max_top", pd.max_top, 0.1, 2.0, "m: a box whose top is lower than this is a person lying (crouching keeps ~1 m)");
  t.add("max_bottom", pd.max_bottom, 0.0, 2.0, "m: ... and whose lowest point is lower than this lies on the floor (not on a sofa)");
  t.add("up_s", pd.up_s, 0.0, 60.0, "seen up again this long ends the alert with person_up");
  t.add("reset_s", pd.reset_s, 0.0, 60.0, "seen up this long before the alert restarts the count");
}

}  // namespace actiond::app
