#include "actiond/sim/contact_sheet.hpp"

#include <algorithm>
#include <cmath>

namespace actiond::sim {

namespace {
// A perceptual ramp (dark blue - cyan - yellow - red) for t in [0, 1].
void ramp(float t, uint8_t rgb[3]) {
  t = std::clamp(t, 0.0f, 1.0f);
  const float r = std::clamp(1.5f - std::abs(4.0f * t - 3.0f), 0.0f, 1.0f);
  const float g = std::clamp(1.5f - std::abs(4.0f * t - 2.0f), 0.0f, 1.0f);
  const float b = std::clamp(1.5f - std::abs(4.0f * t - 1.0f), 0.0f, 1.0f);
  rgb[0] = uint8_t(255 * r), rgb[1] = uint8_t(255 * g), rgb[2] = uint8_t(255 * b);
}
}  // namespace

void depth_color(float m, uint8_t rgb[3]) {
  if (!(m > 0)) {
    rgb[0] = rgb[1] = rgb[2] = 0;
    return;
  }
  ramp((m - 0.5f) / 4.5f, rgb);
}

void instance_color(uint16_t id, uint8_t rgb[3]) {
  static const uint8_t palette[8][3] = {{230, 25, 75},  {60, 180, 75},  {255, 225, 25}, {0, 130, 200},
                                        {245, 130, 48}, {145, 30, 180}, {70, 240, 240}, {240, 50, 230}};
  if (id == 0) {
    rgb[0] = rgb[1] = rgb[2] = 0;
    return;
  }
  for (int c = 0; c < 3; ++c) rgb[c] = palette[(id - 1) % 8][c];
}

void speed_color(float mps, uint8_t rgb[3]) {
  if (!std::isfinite(mps)) {
    rgb[0] = rgb[1] = rgb[2] = 0;
    return;
  }
  if (mps < 1e-4f) {
    rgb[0] = rgb[1] = rgb[2] = 40;  // static scenery
    return;
  }
  ramp(0.1f + 0.9f * std::min(1.0f, mps / 3.0f), rgb);
}

ContactSheet::ContactSheet(int columns, int tw, int th) : columns_(columns), tw_(tw), th_(th) {
  img_.width = columns * tw;
  img_.height = 4 * th;
  img_.channels = 3;
  img_.data.assign(size_t(img_.width) * img_.height * 3, 0);
}

void ContactSheet::add(const Frame& f) {
  if (filled_ >= columns_) return;
  const int W = f.depth.width, H = f.depth.height;
  const int x0 = filled_ * tw_;
  for (int row = 0; row < 4; ++row)
    for (int y = 0; y < th_; ++y)
      for (int x = 0; x < tw_; ++x) {
        const int u = std::min(W - 1, x * W / tw_), v = std::min(H - 1, y * H / th_);
        const size_t i = size_t(v) * W + u;
        uint8_t* out = &img_.data[(size_t(row * th_ + y) * img_.width + x0 + x) * 3];
        switch (row) {
          case 0: depth_color(f.depth.data[i] * f.depth.unit_m, out); break;
          case 1:
            if (!f.color.empty()) std::copy_n(&f.color.data[3 * i], 3, out);
            break;
          case 2:
            if (!f.truth.instance.empty()) instance_color(f.truth.instance[i], out);
            break;
          case 3:
            if (!f.truth.flow.empty()) {
              const float* v3 = &f.truth.flow[3 * i];
              speed_color(std::sqrt(v3[0] * v3[0] + v3[1] * v3[1] + v3[2] * v3[2]), out);
            }
            break;
        }
      }
  // A thin separator between columns.
  for (int y = 0; y < img_.height; ++y) {
    uint8_t* p = &img_.data[(size_t(y) * img_.width + x0) * 3];
    p[0] = p[1] = p[2] = 255;
  }
  ++filled_;
}

}  // namespace actiond::sim
