#pragma once
// The structured-light depth sensor model (Kinect v1 / Xtion) applied to an ideal render:
//   depth from disparity: d = f_native * b / z (pixels of the native 640-wide IR camera), measured
//     d' = round8(d + N(0, sigma_d^2)) with 1/8-pixel quantisation, z' = f_native * b / d'; so the
//     depth step and the noise grow with z^2: sigma_z ~ z^2 / (f b) * sqrt(sigma_d^2 + (1/8)^2 / 12)
//   projector shadow: the projector sits `baseline` to the right (+x) of the IR camera; a pixel
//     seen by the camera but not lit by the projector has no depth (the band left of a person)
//   grazing surfaces lose depth (cosine of incidence below grazing_cos_hi fades to none at _lo),
//   depth edges are ragged (edge_jitter), dark hair absorbs the infrared (material dropout),
//   range limits min_range .. max_range, an invalid band at the left border (registration)
//   colour: gain flicker per frame and Gaussian noise per channel
//   time: 30 fps with timestamp jitter and occasional dropped frames (see SyntheticCamera)
// Depth is written in millimetres (unit_m 0.001).
#include "actiond/core/frame.hpp"
#include "actiond/sim/random.hpp"
#include "actiond/sim/renderer.hpp"

#include <string>

namespace actiond::sim {

struct SensorParams {
  float baseline_m = 0.075f;       // projector to IR camera
  float disparity_sigma_px = 0.05f;  // random disparity error (native pixels)
  float disparity_step_px = 0.125f;  // quantisation (1/8 pixel); 0 = none
  float min_range_m = 0.5f, max_range_m = 5.0f;
  bool projector_shadow = true;
  float grazing_cos_hi = 0.30f;  // full depth above this cosine of incidence (~73 deg)
  float grazing_cos_lo = 0.12f;  // no depth below (~83 deg)
  float edge_jitter = 0.35f;     // chance that a pixel on a depth edge takes its neighbour's depth
  bool material_dropout = true;  // dark hair etc.
  int left_border_px = 8;        // invalid columns at the left (registration), at 640 wide
  float color_sigma = 2.5f;      // colour noise, levels of 255
  float color_gain_sigma = 0.01f;  // per-frame exposure flicker
  double timestamp_jitter_s = 0.001;  // sd of capture-time jitter
  double drop_probability = 0.003;    // chance that a frame is lost

  // A perfect sensor: true depth (rounded to mm), no shadow, no noise (for tests).
  static SensorParams ideal();
  // JSON text of the parameters (recorded in .rgbd metadata).
  std::string to_json() const;
};

// The expected standard deviation of depth (m) at distance z on a fronto-parallel surface.
double depth_sigma_model(const SensorParams& p, double native_fx, double z);

class DepthSensor {
 public:
  DepthSensor(const CameraIntrinsics& k, const SensorParams& p);
  // Turns an ideal render into a frame: depth (mm), colour, truth.instance and truth.flow
  // (NaN where the depth is invalid). truth.people is left to the caller.
  void capture(const RenderBuffers& in, Rng& rng, Frame& out);
  const SensorParams& params() const { return p_; }
  double native_fx() const { return native_fx_; }

 private:
  CameraIntrinsics k_;
  SensorParams p_;
  double native_fx_;
  std::vector<float> zd_;      // depth after edge jitter
  std::vector<uint32_t> src_;  // the pixel whose surface gave that depth
};

}  // namespace actiond::sim
