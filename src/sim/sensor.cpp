#include "actiond/sim/sensor.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace actiond::sim {

SensorParams SensorParams::ideal() {
  SensorParams p;
  p.disparity_sigma_px = 0;
  p.disparity_step_px = 0;
  p.projector_shadow = false;
  p.grazing_cos_hi = p.grazing_cos_lo = 0;
  p.edge_jitter = 0;
  p.material_dropout = false;
  p.left_border_px = 0;
  p.color_sigma = 0;
  p.color_gain_sigma = 0;
  p.timestamp_jitter_s = 0;
  p.drop_probability = 0;
  p.min_range_m = 0.05f;
  p.max_range_m = 60.0f;
  return p;
}

std::string SensorParams::to_json() const {
  nlohmann::json j = {{"model", "structured light (Kinect v1 / Xtion)"},
                      {"baseline_m", baseline_m},
                      {"disparity_sigma_px", disparity_sigma_px},
                      {"disparity_step_px", disparity_step_px},
                      {"min_range_m", min_range_m},
                      {"max_range_m", max_range_m},
                      {"projector_shadow", projector_shadow},
                      {"grazing_cos_hi", grazing_cos_hi},
                      {"grazing_cos_lo", grazing_cos_lo},
                      {"edge_jitter", edge_jitter},
                      {"material_dropout", material_dropout},
                      {"left_border_px", left_border_px},
                      {"color_sigma", color_sigma},
                      {"color_gain_sigma", color_gain_sigma},
                      {"timestamp_jitter_s", timestamp_jitter_s},
                      {"drop_probability", drop_probability}};
  return j.dump();
}

double depth_sigma_model(const SensorParams& p, double native_fx, double z) {
  const double fb = native_fx * p.baseline_m;
  const double sd = std::sqrt(double(p.disparity_sigma_px) * p.disparity_sigma_px +
                              double(p.disparity_step_px) * p.disparity_step_px / 12.0);
  const double s = z * z / fb * sd;
  return std::sqrt(s * s + 1e-6 / 12.0);  // + rounding to whole millimetres
}

DepthSensor::DepthSensor(const CameraIntrinsics& k, const SensorParams& p) : k_(k), p_(p) {
  // Disparity is measured in pixels of the native VGA IR camera, whatever the output size.
  native_fx_ = k.fx * 640.0 / k.width;
}

void DepthSensor::capture(const RenderBuffers& in, Rng& rng, Frame& out) {
  const int W = in.width, H = in.height;
  const size_t n = size_t(W) * H;
  out.depth.width = W, out.depth.height = H, out.depth.unit_m = 0.001f;
  out.depth.data.resize(n);
  out.color.width = W, out.color.height = H;
  out.color.data.resize(3 * n);
  out.truth.instance.resize(n);
  out.truth.flow.resize(3 * n);
  zd_.resize(n);
  src_.resize(n);

  // Ragged depth edges: a pixel on a discontinuity may take a neighbour's surface.
  for (size_t i = 0; i < n; ++i) zd_[i] = in.z[i], src_[i] = uint32_t(i);
  if (p_.edge_jitter > 0) {
    for (int v = 1; v + 1 < H; ++v)
      for (int u = 1; u + 1 < W; ++u) {
        const size_t i = size_t(v) * W + u;
        const float z = in.z[i];
        const size_t nb[4] = {i - 1, i + 1, i - W, i + W};
        int cand[4], nc = 0;
        for (int k = 0; k < 4; ++k) {
          const float zn = in.z[nb[k]];
          if (std::abs(zn - z) > std::max(0.04f, 0.03f * z)) cand[nc++] = k;
        }
        if (nc == 0 || !rng.chance(p_.edge_jitter)) continue;
        const size_t j = nb[cand[rng.uniform_int(0, nc - 1)]];
        zd_[i] = in.z[j], src_[i] = uint32_t(j);
      }
  }

  const double fb_native = native_fx_ * p_.baseline_m;
  const float fb_out = float(k_.fx * p_.baseline_m);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const int border = int(std::lround(p_.left_border_px * W / 640.0));
  const float gain = 255.0f * (1.0f + p_.color_gain_sigma * rng.normal());
  for (int v = 0; v < H; ++v) {
    // Projector shadow (rectified along x): scanning from the right, a pixel is lit only when its
    // projector column lies left of every projector column seen so far on this row.
    float min_up = std::numeric_limits<float>::infinity();
    for (int u = W - 1; u >= 0; --u) {
      const size_t i = size_t(v) * W + u;
      const float z = zd_[i];
      bool valid = std::isfinite(z);
      if (valid && p_.projector_shadow) {
        const float up = float(u) - fb_out / z;
        if (up < min_up + 1e-3f) min_up = up;
        else valid = false;
      }
      if (valid && (z < p_.min_range_m || z > p_.max_range_m)) valid = false;
      if (valid && u < border) valid = false;
      const uint32_t s = src_[i];
      if (valid && p_.grazing_cos_hi > 0) {
        const float c = in.incidence[s];
        if (c < p_.grazing_cos_lo) valid = false;
        else if (c < p_.grazing_cos_hi &&
                 rng.uniform() < (p_.grazing_cos_hi - c) / (p_.grazing_cos_hi - p_.grazing_cos_lo))
          valid = false;
      }
      if (valid && p_.material_dropout && in.ir_dropout[s] > 0 && rng.uniform() < in.ir_dropout[s]) valid = false;
      uint16_t mm = 0;
      if (valid) {
        double zm = z;
        if (p_.disparity_sigma_px > 0 || p_.disparity_step_px > 0) {
          double d = fb_native / z;
          if (p_.disparity_sigma_px > 0) d += p_.disparity_sigma_px * rng.normal();
          if (p_.disparity_step_px > 0) d = std::round(d / p_.disparity_step_px) * p_.disparity_step_px;
          zm = d > 0 ? fb_native / d : 1e9;
        }
        if (zm < p_.min_range_m || zm > p_.max_range_m || zm >= 65.535) valid = false;
        else mm = uint16_t(std::max(1L, std::lround(zm * 1000.0)));
      }
      out.depth.data[i] = mm;
      // Instance ids follow the depth: a ragged edge pixel belongs to whoever gave its depth.
      out.truth.instance[i] = mm ? in.owner[s] : in.owner[i];
      for (int c = 0; c < 3; ++c) out.truth.flow[3 * i + c] = mm ? in.flow[3 * s + c] : nan;
    }
  }
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      float x = in.color[3 * i + c] * gain;
      if (p_.color_sigma > 0) x += p_.color_sigma * rng.normal();
      out.color.data[3 * i + c] = uint8_t(std::clamp(std::lround(x), 0L, 255L));
    }
}

}  // namespace actiond::sim
