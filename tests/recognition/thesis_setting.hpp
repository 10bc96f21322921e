#pragma once
// The thesis's flow setting (thesis 6.1-6.2, config/thesis6.toml): the mean velocity and occupancy
// of a 3x3x4 grid turned to the facing, 10 frames concatenated, k-NN after PCA, 16 agreeing
// frames (the counters, not the decoder), a segment starting at its first agreeing frame. The recognition defaults are depth motion maps; the tests of the flow descriptor, of
// concatenated windows and of the recogniser on synthetic flow clouds use this setting.
#include "actiond/recognition/params.hpp"

namespace actiond::test {

inline recognition::DescriptorParams thesis_descriptor() {
  recognition::DescriptorParams d;
  d.features = recognition::Features::mean;
  d.nx = 3, d.ny = 3, d.nz = 4;
  d.occupancy = true;
  d.facing = recognition::Facing::cloud;
  return d;
}

inline recognition::WindowParams thesis_window() {
  recognition::WindowParams w;
  w.length = 10;
  w.pooling = recognition::Pooling::concat;
  w.pyramid_split = recognition::PyramidSplit::frames;
  return w;
}

inline recognition::RecognitionParams thesis_params() {
  recognition::RecognitionParams p;
  p.descriptor = thesis_descriptor();
  p.window = thesis_window();
  p.classifier.type = recognition::ClassifierType::knn;
  p.classifier.pca_max_components = 64;
  p.segmenter.agree_frames = 16;
  p.segmenter.start_from = recognition::StartFrom::run;
  p.decoder.type = recognition::DecoderType::counters;  // config/thesis6.toml: its figures were measured with the counters
  return p;
}

}  // namespace actiond::test
