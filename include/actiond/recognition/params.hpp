#pragma once
// Parameters of the recognition module, loaded from the [recognition] section of the config file
// (bound in src/app/options_recognition.cpp; defaults here are the shipped defaults).
// The defaults are the continuous setting that recognised best on the synthetic multi-person
// scenes (README, "Continuous recognition"): depth motion maps of 4 cm cells, DMM-HOG over a
// 12-frame window, kernel ridge, 24 agreeing frames; models/scenes-dmm.model fits them. The
// thesis's own setting (mean flow per cell of a 3x3x4 grid, 10 frames concatenated, k-NN) is
// config/thesis6.toml with models/thesis6.model: on those scenes it reached segment F1 0.28-0.32
// against 0.51-0.55.
// The descriptor and window sections must match the model file (ActionModel::check_fits); the
// classifier section is what actiond-train uses; segmenter and global cues act at run time.
//
// One declaration per setting: each struct's `fields(f)` lists its settings once, as
//   f(key, &Struct::member, lo, hi, comment)   a number in [lo, hi]
//   f(key, &Struct::member, comment)           a bool, or a choice (an enum: its names() are the words)
// and everything that names settings walks that list: the config's option table (the key in its
// section, the range, the comment of config/actiond.toml and docs/configuration.md:
// app/options_recognition.cpp), the model file (ActionModel::save and load, which checks the same
// ranges) and ActionModel::check_fits. A new setting is its member and one line in the list. (A
// visitor over member pointers rather than a table: the members have different types, and each
// consumer is a few lines; before, each setting was written out in five places that drifted.)
#include "actiond/core/named_enum.hpp"

#include <array>
#include <string>
#include <string_view>

namespace actiond::recognition {

// Each choice's names, in enumerator order, are what the config file and the model file say
// (named_enum.hpp); the comments at the fields say what they mean.
enum class Features { mean, median, kinematic, dmm };
constexpr auto names(Features) { return name_list("mean", "median", "kinematic", "dmm"); }
enum class Facing { none, cloud };
constexpr auto names(Facing) { return name_list("none", "cloud"); }
enum class Sampling { window, uniform, mixed, sliding };
constexpr auto names(Sampling) { return name_list("window", "uniform", "mixed", "sliding"); }
enum class Normalisation { none, l2, zscore };
constexpr auto names(Normalisation) { return name_list("none", "l2", "zscore"); }
enum class Pooling { concat, pyramid, hog };
constexpr auto names(Pooling) { return name_list("concat", "pyramid", "hog"); }
enum class HogCrop { motion, box };
constexpr auto names(HogCrop) { return name_list("motion", "box"); }
enum class PyramidSplit { frames, energy };
constexpr auto names(PyramidSplit) { return name_list("frames", "energy"); }
enum class ClassifierType { nn, knn, gmm, lda, crc, svm, kelm };
constexpr auto names(ClassifierType) { return name_list("nn", "knn", "gmm", "lda", "crc", "svm", "kelm"); }
enum class Metric { euclidean, mahalanobis };
constexpr auto names(Metric) { return name_list("euclidean", "mahalanobis"); }
enum class Covariance { diagonal, full };
constexpr auto names(Covariance) { return name_list("diagonal", "full"); }
enum class KelmKernel { gaussian, blocks };
constexpr auto names(KelmKernel) { return name_list("gaussian", "blocks"); }
enum class Fusion { off, locomotion, posture, state };
constexpr auto names(Fusion) { return name_list("off", "locomotion", "posture", "state"); }
enum class LabelTime { window, frame };
constexpr auto names(LabelTime) { return name_list("window", "frame"); }
enum class StartFrom { run, argmax, gap };
constexpr auto names(StartFrom) { return name_list("run", "argmax", "gap"); }
enum class LocomotionCue { label, speed };
constexpr auto names(LocomotionCue) { return name_list("label", "speed"); }
enum class DecoderType { hsmm, counters };
constexpr auto names(DecoderType) { return name_list("hsmm", "counters"); }
enum class VelocitySearch { seconds, frames };
constexpr auto names(VelocitySearch) { return name_list("seconds", "frames"); }

// The per-frame voxel-grid flow descriptor (thesis 6.1).
struct DescriptorParams {
  int nx = 45, ny = 30, nz = 60;    // cells across (lateral), along (facing) and up (thesis: 3x3x4 etc.)
  Features features = Features::dmm;  // mean | median | kinematic (thesis 6.1.2, 3 or 15 values per cell)
                                    // | dmm (depth motion maps, motion_maps.hpp: nx x nz, ny x nz, nx x ny maps)
  bool occupancy = false;           // one more value per cell: the fraction of the cloud's points in it
  double occupancy_weight = 0.5;    // m/s that a cell holding all points is worth beside velocities
  Facing facing = Facing::none;     // none (ground axes) | cloud (turned to the estimated facing)
  int min_points = 20;              // fewer valid points: the frame has no descriptor
  int min_kinematic_points = 6;     // points for a least-squares velocity gradient in a (sub)cell
  double motion_threshold = 0.0;    // dmm: a cell's |map_t - map_t-1| below this is no motion (0 = off)
  // The axes turned by this about the vertical (degrees, counter-clockwise seen from above): views
  // the camera did not see, for training and test_turns (ClassifierParams::augment_turn_deg); 0 in a model.
  double turn_deg = 0.0;
  bool operator==(const DescriptorParams&) const = default;

  // Every setting once (see the top of this file).
  template <class F>
  static void fields(F&& f) {
    using P = DescriptorParams;
    // Up to 96: the depth motion maps (features = dmm, pooling = hog) work on fine maps (2-5 cm cells).
    f("nx", &P::nx, 1, 96, "cells across the person (lateral axis)");
    f("ny", &P::ny, 1, 96, "cells along the facing direction");
    f("nz", &P::nz, 1, 96, "cells up the body");
    f("features", &P::features, "per cell: mean velocity (3), median velocity (3), or kinematic (15: mean "
        "velocity, min/max/mean divergence and curl); or dmm: depth motion maps (front nx x nz, side ny x "
        "nz, top nx x ny; with occupancy also the maps)");
    f("occupancy", &P::occupancy, "add per cell the fraction of the person's points in it");
    f("occupancy_weight", &P::occupancy_weight, 0.0, 100.0, "weight of the occupancy values (m/s per unit "
        "fraction)");
    f("facing", &P::facing, "grid axes: ground axes, or turned to the person's estimated facing (view "
        "invariance)");
    f("min_points", &P::min_points, 1, 100000, "fewer valid points: no descriptor for that frame");
    f("min_kinematic_points", &P::min_kinematic_points, 4, 1000, "points needed for a least-squares "
        "velocity gradient");
    f("motion_threshold", &P::motion_threshold, 0.0, 1.0, "dmm: a map cell's change below this (fraction "
        "of the box) is no motion (0 = off)");
  }
};

// The sequence of thesis 6.2.2: `length` frame descriptors concatenated and normalised.
struct WindowParams {
  int length = 12;                       // frames per sequence (thesis: 10)
  Sampling train_sampling = Sampling::sliding;  // window | uniform | mixed | sliding (Table 6.1 + ours)
  int mixed_span = 2;                    // mixed: centred window of mixed_span x length frames, sampled uniformly
  int sliding_stride = 2;                // sliding: frames between successive training windows
  Normalisation normalisation = Normalisation::zscore;  // none | l2 (whole vector) | zscore (per dimension, from training)
  Pooling pooling = Pooling::hog;        // concat (thesis) | pyramid (temporal pyramid of means, temporal_pyramid.hpp)
                                         // | hog (dmm only: gradient histograms of the window's maps, motion_map_hog.hpp)
  int pyramid_levels = 3;                // pyramid, hog: levels 0 .. n-1 (1 + 2 + 4 parts for 3)
  int hog_cells = 6;                     // hog: each map's crop is cut into hog_cells x hog_cells cells
  int hog_bins = 8;                      // hog: unsigned orientations per cell; 0 = the cells' mean (a resized map)
  HogCrop hog_crop = HogCrop::motion;    // hog: motion (each view's bounding box of motion over the window) | box
  PyramidSplit pyramid_split = PyramidSplit::energy;  // hog: the parts of a level hold equal numbers of frames | equal shares of
                                         // the window's motion ("energy": aligns the phases of an action done at
                                         // another pace or after a pause)
  bool hog_profile = false;              // hog: also the window's motion profile (motion_map_hog.hpp): per part,
                                         // each view's share of its motion and the part's share of the frames
  bool operator==(const WindowParams&) const = default;

  // Every setting once (see the top of this file).
  template <class F>
  static void fields(F&& f) {
    using P = WindowParams;
    f("length", &P::length, 1, 200, "frames per sequence");
    f("train_sampling", &P::train_sampling, "training: how a longer clip becomes sequences (Table 6.1, "
        "plus sliding windows)");
    f("mixed_span", &P::mixed_span, 1, 20, "mixed sampling: centred window of this many sequence lengths, "
        "sampled uniformly");
    f("sliding_stride", &P::sliding_stride, 1, 100, "sliding sampling: frames between training windows");
    f("normalisation", &P::normalisation, "normalisation of the whole sequence vector");
    f("pooling", &P::pooling, "the window's frames concatenated (thesis), a temporal pyramid of their "
        "means, or (features = dmm) gradient histograms of the window's depth motion maps (DMM-HOG)");
    f("pyramid_levels", &P::pyramid_levels, 1, 6, "pyramid and hog pooling: levels (1 + 2 + 4 parts for 3)");
    f("hog_cells", &P::hog_cells, 1, 64, "hog pooling: each map's crop is cut into this many x this many "
        "cells");
    f("hog_bins", &P::hog_bins, 0, 36, "hog pooling: orientation bins per cell (0 = the cells' mean "
        "motion, a resized map)");
    f("hog_crop", &P::hog_crop, "hog pooling: crop each view to its bounding box of motion over the "
        "window, or keep the box");
    f("pyramid_split", &P::pyramid_split, "hog pooling: a level's parts hold equal numbers of frames, or "
        "equal shares of the window's motion (aligns the phases of an action done at another pace)");
    f("hog_profile", &P::hog_profile, "hog pooling: also each part's motion profile (the views' shares of "
        "its motion, its share of the frames), which the unit-length histograms leave out");
  }
};

// What actiond-train fits (recorded in the model; not checked against the config).
struct ClassifierParams {
  ClassifierType type = ClassifierType::kelm;  // nn | knn | gmm | lda | crc | svm | kelm
  Metric metric = Metric::euclidean;   // euclidean | mahalanobis (nn and knn)
  int k = 5;                           // knn: neighbours in the distance-weighted vote
  double pca_variance = 0.95;          // keep components up to this fraction of variance; 0 = no PCA
  int pca_max_components = 128;
  double mahalanobis_shrinkage = 0.2;  // covariance -> (1-s) S + s (tr S / d) I (mahalanobis and lda)
  int gmm_components = 2;              // Gaussians per class
  Covariance gmm_covariance = Covariance::diagonal;  // diagonal | full
  double gmm_regularisation = 1e-2;    // added to variances, relative to the mean variance
  int gmm_iterations = 50;
  int seed = 1;                        // k-means++ initialisation
  double crc_lambda = 0.01;            // crc: l2 regularisation of the code, relative to the mean of diag(A'A) (= 1)
  double svm_c = 1.0;                  // svm: cost of a margin violation (one-vs-rest linear machines)
  int svm_iterations = 200;            // svm: at most this many passes of dual coordinate descent
  double kelm_c = 100.0;               // kelm: cost of the regression's errors (ridge 1 / C)
  double kelm_gamma = 1.0;             // kelm: Gaussian kernel width, relative to the mean squared sample distance
  KelmKernel kelm_kernel = KelmKernel::gaussian;  // kelm: gaussian (over the whole vector) | blocks (the mean of a Gaussian
                                         // kernel per block of the pooling: hog's maps and parts; needs no PCA)
  int kelm_block_components = 32;      // kelm blocks: each block's distances over its first principal components
  double augment_turn_deg = 0.0;       // each training clip also seen turned by +- this about the vertical (0 = off)
  bool test_turns = false;             // recognition also classifies those two turned views and averages the scores
  bool operator==(const ClassifierParams&) const = default;

  // Every setting once (see the top of this file).
  template <class F>
  static void fields(F&& f) {
    using P = ClassifierParams;
    f("type", &P::type, "nearest neighbour, distance-weighted k-NN, a Gaussian mixture per class, linear "
        "discriminants, collaborative representation, one-vs-rest linear SVMs, or kernel ridge regression "
        "(kernel ELM)");
    f("metric", &P::metric, "nn/knn distance (Mahalanobis uses a shrunk covariance after PCA)");
    f("k", &P::k, 1, 100, "knn: neighbours that vote");
    f("pca_variance", &P::pca_variance, 0.0, 1.0, "PCA keeps this fraction of the variance (0 = no PCA)");
    f("pca_max_components", &P::pca_max_components, 1, 4096, "PCA: at most this many components");
    f("mahalanobis_shrinkage", &P::mahalanobis_shrinkage, 0.0, 1.0, "covariance shrinkage towards a scaled "
        "identity (mahalanobis metric and lda)");
    f("gmm_components", &P::gmm_components, 1, 32, "gmm: Gaussians per class");
    f("gmm_covariance", &P::gmm_covariance, "gmm: covariance form");
    f("gmm_regularisation", &P::gmm_regularisation, 0.0, 10.0, "gmm: variance floor relative to the mean "
        "variance");
    f("gmm_iterations", &P::gmm_iterations, 1, 1000, "gmm: EM iterations");
    f("seed", &P::seed, 0, 1 << 30, "gmm: seed of the k-means++ initialisation");
    f("crc_lambda", &P::crc_lambda, 1e-6, 100.0, "crc: l2 regularisation of the collaborative code (a "
        "training sample has unit energy)");
    f("svm_c", &P::svm_c, 1e-6, 1e6, "svm: cost of a margin violation (larger: fits the training windows "
        "more closely)");
    f("svm_iterations", &P::svm_iterations, 1, 100000, "svm: at most this many passes of dual coordinate "
        "descent");
    f("kelm_c", &P::kelm_c, 1e-6, 1e9, "kelm: cost of the regression's errors (larger: fits the training "
        "windows more closely)");
    f("kelm_gamma", &P::kelm_gamma, 1e-6, 1e6, "kelm: Gaussian kernel width, relative to the mean squared "
        "distance between training samples");
    f("kelm_kernel", &P::kelm_kernel, "kelm: one Gaussian kernel over the whole vector, or the mean of one "
        "per block of the hog pooling (each part's maps, the profile), each on its own scale (needs "
        "pca_variance = 0)");
    f("kelm_block_components", &P::kelm_block_components, 1, 4096, "kelm blocks: each block's distances "
        "over its first this many principal components (fewer values than this: all)");
    f("augment_turn_deg", &P::augment_turn_deg, 0.0, 60.0, "training: each clip also enters turned by +- "
        "this many degrees about the vertical (views the camera did not see; 0 = off)");
    f("test_turns", &P::test_turns, "recognition also classifies each window turned by +- augment_turn_deg "
        "and averages the three views' scores (about three times the recognition time per person)");
  }
};

// Continuous recognition (thesis 6.2.2, left for later there): from per-frame predictions to
// action segments.
struct SegmenterParams {
  int agree_frames = 20;         // frames with the same confident label that start an action ...
  int agree_window = 0;          // ... among the last this many frames (0 or fewer than agree_frames:
                                 // consecutive); at most ActionSegmenter::kMaxWindow. A window longer
                                 // than agree_frames lets a label that flickers with another start anyway.
  double min_confidence = 0.55;  // a prediction below this counts as "no label"
  int release_frames = 25;       // frames without the current label (confidently) before it ends
  double track_timeout_s = 1.0;  // a track not seen for this long is ended
  Fusion fusion = Fusion::posture;  // off | locomotion | posture (locomotion + vertical velocity: sitting_down vs getting_up) | state (posture + seated / standing state)
  double smoothing_s = 0.15;     // time constant of the per-track class-score average (0 = off)
  LabelTime label_time = LabelTime::window;  // a window's label dates segments at: window (its middle) | frame (the newest frame)
  // A new segment starts at its first agreeing frame (run), or earlier: where its label became the
  // best class, confident or not (argmax), or also across the frames without a label just before
  // (gap); never before the previous segment's end.
  StartFrom start_from = StartFrom::gap;
  double locomotion_min_kmh = 2.5;  // fusion: the cues' walking/jogging/running wins only at this speed or more
  // fusion: what says a person walks or stands still: the global cues' label, or the centroid
  // speed alone (>= locomotion_min_kmh: the locomotion class of that speed; below still_max_kmh:
  // still, no locomotion class).
  LocomotionCue locomotion_cue = LocomotionCue::speed;  // label | speed (docs/recognition.md: speed is better)
  double still_max_kmh = 1.0;

  // Every setting once (see the top of this file).
  template <class F>
  static void fields(F&& f) {
    using P = SegmenterParams;
    f("agree_frames", &P::agree_frames, 1, 1000, "confident agreeing frames that start an action");
    f("agree_window", &P::agree_window, 0, 128, "... among the last this many frames (0 = agree_frames: "
        "consecutive; longer: a label that flickers with another still starts)");
    f("min_confidence", &P::min_confidence, 0.0, 1.0, "predictions below this confidence count as no label");
    f("release_frames", &P::release_frames, 1, 1000, "frames without the current action before it ends");
    f("track_timeout_s", &P::track_timeout_s, 0.0, 60.0, "a track unseen this long ends its action");
    f("fusion", &P::fusion, "combine with the global cues: off; locomotion (centroid speed decides "
        "locomotion classes); posture (locomotion, and vertical velocity decides sitting_down vs "
        "getting_up); state (posture, and while still: seated -> the last vertical motion decides, "
        "standing tall -> neither)");
    f("smoothing_s", &P::smoothing_s, 0.0, 10.0, "time constant of the class-score average per track (0 = "
        "off)");
    f("label_time", &P::label_time, "the time a window's label describes, where segments start and end: "
        "window (the middle of the window, half a window before the frame) or frame (the newest frame); "
        "events are emitted at the frame either way");
    f("start_from", &P::start_from, "where a new action's segment starts: run (its first agreeing frame), "
        "argmax (where its label became the best class, confident or not) or gap (argmax, and across the "
        "frames without a label before it); never before the previous action's end");
    f("locomotion_min_kmh", &P::locomotion_min_kmh, 0.0, 100.0, "fusion: the global cues' locomotion label "
        "overrides the classifier only at this centroid speed or more");
    f("locomotion_cue", &P::locomotion_cue, "fusion: what says a person walks or stands still: the global "
        "cues' label, or the centroid speed alone (locomotion_min_kmh or more: the locomotion class of "
        "that speed; below still_max_kmh: no locomotion class)");
    f("still_max_kmh", &P::still_max_kmh, 0.0, 100.0, "fusion with locomotion_cue = speed: below this "
        "centroid speed a person is still (no locomotion class)");
  }
};

// From per-frame class scores to segments with a model of time (action_decoder.hpp), in place of
// the segmenter's agree / release counters; the durations and which action follows which come
// from the model (TimingPriors, learned by actiond-train from the training scenes).
struct DecoderParams {
  // counters by default: on the selection scenes and MSR continuous the decoder started actions
  // sooner (1.1 s against 1.9 s) and found more, but cut them into more false segments
  // (docs/recognition.md); it is there to be chosen, not yet the default.
  DecoderType type = DecoderType::counters;  // hsmm (ActionDecoder) | counters (ActionSegmenter's agree / release frames)
  int lag_frames = 9;            // a frame's label is final this many frames later: action_started comes this late
  double min_fraction = 0.5;     // a segment lasts at least this fraction of its class's short length (10th
                                 // percentile of the training segments) ...
  int max_min_frames = 30;       // ... and at most this many frames need to agree
  double emission_weight = 1.0;  // the per-frame scores' log weighed against the durations' and transitions'
  int bridge_frames = 12;        // at most this many frames of no action (the transition class) inside an action do not end it

  // Every setting once (see the top of this file).
  template <class F>
  static void fields(F&& f) {
    using P = DecoderParams;
    f("type", &P::type, "hsmm (fixed-lag Viterbi over chains of states, one chain per class: a minimum "
        "length, then a geometric tail) or counters (the segmenter's agree / release frames)");
    f("lag_frames", &P::lag_frames, 0, 300, "hsmm: a frame's label is final this many frames later "
        "(action_started comes this many frames after the decoded start)");
    f("min_fraction", &P::min_fraction, 0.0, 10.0, "hsmm: a segment lasts at least this fraction of its "
        "class's short length (10th percentile of the training segments' lengths)");
    f("max_min_frames", &P::max_min_frames, 1, 1000, "hsmm: a segment's minimum length is at most this "
        "many frames");
    f("emission_weight", &P::emission_weight, 0.01, 100.0, "hsmm: weight of the per-frame scores' log "
        "against the durations' and transitions'");
    f("bridge_frames", &P::bridge_frames, 0, 1000, "hsmm: at most this many frames of no action (the "
        "transition class) between two stretches of the same action join them into one");
  }
};

// The global cues of thesis chapter 4, with thresholds per second (not per frame, thesis 4.3).
struct GlobalCuesParams {
  VelocitySearch velocity_search = VelocitySearch::seconds;  // seconds | frames (thesis 4.1.1 backward search)
  double back_seconds = 0.5;
  int back_frames = 10;
  double standing_max_kmh = 0.2;   // thesis 4.2
  double walking_max_kmh = 6.0;
  double jogging_max_kmh = 8.0;
  double vertical_rate = 0.15;     // m/s of centroid height change that counts as lowering / rising
  // Box height below this fraction of the standing height: seated. Seated on a 0.45 m chair the
  // head is at about 0.77 of the stature (sitting height ~0.52 + seat ~0.25), so 0.78 sat on the
  // mean and missed half the seated frames; a walking or running box stays above 0.9.
  double sit_height_fraction = 0.85;
  double sit_aspect = 2.2;         // ... or box height / max(width, depth) below this, while the
                                   // standing height is not known yet (tallest box < known_standing_m)
  double known_standing_m = 1.35;  // a track whose tallest box reached this has been seen standing
  double sit_max_kmh = 1.5;        // nobody seated moves faster than this: above it, not seated
  double hold_s = 0.3;             // a new label must persist this long before it is reported

  // Every setting once (see the top of this file).
  template <class F>
  static void fields(F&& f) {
    using P = GlobalCuesParams;
    f("velocity_search", &P::velocity_search, "backward search for the centroid velocity");
    f("back_seconds", &P::back_seconds, 0.01, 10.0, "seconds to look back for the velocity");
    f("back_frames", &P::back_frames, 1, 1000, "frames to look back for the velocity");
    f("standing_max_kmh", &P::standing_max_kmh, 0.0, 100.0, "below: standing (thesis 0.2 km/h)");
    f("walking_max_kmh", &P::walking_max_kmh, 0.0, 100.0, "below: walking (thesis 6 km/h)");
    f("jogging_max_kmh", &P::jogging_max_kmh, 0.0, 100.0, "below: jogging, above: running (thesis 8 km/h)");
    f("vertical_rate", &P::vertical_rate, 0.0, 10.0, "m/s of centroid height change that is lowering or "
        "rising");
    f("sit_height_fraction", &P::sit_height_fraction, 0.0, 1.0, "box height below this fraction of the "
        "standing height: seated");
    f("sit_aspect", &P::sit_aspect, 0.0, 10.0, "or box height / max(width, depth) below this: seated (only "
        "until the track was seen standing)");
    f("known_standing_m", &P::known_standing_m, 0.0, 3.0, "a track whose tallest box reached this height "
        "(m) has been seen standing: the aspect rule is off");
    f("sit_max_kmh", &P::sit_max_kmh, 0.0, 100.0, "horizontal speed above which a person is never taken as "
        "seated");
    f("hold_s", &P::hold_s, 0.0, 10.0, "a new label must hold this long before it is reported (hysteresis)");
  }
};

// The person_down alert (PersonDown): someone lying on the floor for `seconds`.
struct PersonDownParams {
  double seconds = 3.0;      // recognition.person_down_s: lying on the floor this long raises person_down
  double max_top = 0.7;      // m: the body's top this low above the floor is lying (crouching is ~1 m)
  double max_bottom = 0.25;  // m: ... and its lowest point this low is on the floor (a sofa's seat is 0.4-0.5 m)
  double up_s = 1.0;         // s: seen up again this long ends the alert (person_up)
  double reset_s = 0.5;      // s: seen up this long before the alert restarts the count

  // Every setting once (see the top of this file).
  template <class F>
  static void fields(F&& f) {
    using P = PersonDownParams;
    f("max_top", &P::max_top, 0.1, 2.0, "m: a box whose top is lower than this is a person lying "
        "(crouching keeps ~1 m)");
    f("max_bottom", &P::max_bottom, 0.0, 2.0, "m: ... and whose lowest point is lower than this lies on "
        "the floor (not on a sofa)");
    f("up_s", &P::up_s, 0.0, 60.0, "seen up again this long ends the alert with person_up");
    f("reset_s", &P::reset_s, 0.0, 60.0, "seen up this long before the alert restarts the count");
  }
};

struct RecognitionParams {
  bool enabled = true;
  DescriptorParams descriptor;
  WindowParams window;
  ClassifierParams classifier;
  SegmenterParams segmenter;
  DecoderParams decoder;
  GlobalCuesParams global_cues;
  PersonDownParams person_down;
};

}  // namespace actiond::recognition
