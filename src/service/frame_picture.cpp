#include "actiond/service/frame_picture.hpp"

#define STB_IMAGE_WRITE_STATIC  // private to this file: io's image_file.cpp has its own copy
#define STB_IMAGE_WRITE_IMPLEMENTATION
// stb is third-party C: its own warnings are not ours to fix.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-but-set-variable"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-function"
#include <stb_image_write.h>
#pragma GCC diagnostic pop

#include <algorithm>
#include <cmath>

namespace actiond::service {
namespace {

// Near to far: red, yellow, green, cyan, blue.
void depth_colour(float t, uint8_t* out) {
  static const float stops[5][3] = {{230, 40, 30}, {245, 210, 40}, {60, 190, 70}, {40, 190, 220}, {40, 60, 200}};
  t = std::clamp(t, 0.0f, 1.0f) * 4;
  const int i = std::min(3, int(t));
  const float f = t - float(i);
  for (int c = 0; c < 3; ++c) out[c] = uint8_t(stops[i][c] + (stops[i + 1][c] - stops[i][c]) * f);
}

// Digits 0-9 in 3x5 pixels, rows top to bottom, 3 bits a row (most significant = left).
constexpr uint16_t kDigits[10] = {0x7B6F, 0x2C97, 0x73E7, 0x73CF, 0x5BC9, 0x79CF, 0x79EF, 0x7249, 0x7BEF, 0x7BCF};

struct Canvas {
  Raster& r;
  void set(int x, int y, const uint8_t* c) {
    if (x < 0 || y < 0 || x >= r.width || y >= r.height) return;
    uint8_t* p = &r.rgb[(size_t(y) * r.width + x) * 3];
    p[0] = c[0], p[1] = c[1], p[2] = c[2];
  }
  void fill(int x0, int y0, int x1, int y1, const uint8_t* c) {
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) set(x, y, c);
  }
  void frame(int x0, int y0, int x1, int y1, int thick, const uint8_t* c) {
    fill(x0, y0, x1, y0 + thick - 1, c);
    fill(x0, y1 - thick + 1, x1, y1, c);
    fill(x0, y0, x0 + thick - 1, y1, c);
    fill(x1 - thick + 1, y0, x1, y1, c);
  }
  // "123" at (x, y), each font pixel `s` pixels, on a dark plate.
  void number(uint64_t v, int x, int y, int s, const uint8_t* c) {
    const std::string digits = std::to_string(v);
    const uint8_t plate[3] = {20, 20, 28};
    fill(x, y, x + int(digits.size()) * 4 * s, y + 6 * s, plate);
    for (size_t k = 0; k < digits.size(); ++k) {
      const uint16_t bits = kDigits[digits[k] - '0'];
      for (int row = 0; row < 5; ++row)
        for (int col = 0; col < 3; ++col)
          if (bits >> (14 - row * 3 - col) & 1) {
            const int px = x + s + int(k) * 4 * s + col * s, py = y + s + row * s;
            fill(px, py, px + s - 1, py + s - 1, c);
          }
    }
  }
};

void write_to_string(void* context, void* data, int size) {
  static_cast<std::string*>(context)->append(static_cast<const char*>(data), size_t(size));
}

}  // namespace

void FramePicture::assign(const FramePicture& o) {
  frame = o.frame, time = o.time, width = o.width, height = o.height, unit_m = o.unit_m;
  depth.assign(o.depth.begin(), o.depth.end());
  rgb.assign(o.rgb.begin(), o.rgb.end());
  boxes.assign(o.boxes.begin(), o.boxes.end());
}

void track_colour(uint64_t track, uint8_t rgb[3]) {
  // HSL(h, 75 %, 45 %) to RGB, as CSS computes it.
  const double h = std::fmod(double(track) * 137.508, 360.0) / 60.0, s = 0.75, l = 0.45;
  const double c = (1 - std::abs(2 * l - 1)) * s, x = c * (1 - std::abs(std::fmod(h, 2.0) - 1)), m = l - c / 2;
  double r = 0, g = 0, b = 0;
  if (h < 1) r = c, g = x;
  else if (h < 2) r = x, g = c;
  else if (h < 3) g = c, b = x;
  else if (h < 4) g = x, b = c;
  else if (h < 5) r = x, b = c;
  else r = c, b = x;
  rgb[0] = uint8_t(std::lround((r + m) * 255)), rgb[1] = uint8_t(std::lround((g + m) * 255));
  rgb[2] = uint8_t(std::lround((b + m) * 255));
}

Raster render_picture(const FramePicture& f, const PictureOptions& o) {
  Raster r;
  if (f.empty() || f.width <= 0 || f.height <= 0 || f.depth.size() != size_t(f.width) * f.height) return r;
  const int step = o.max_width > 0 ? std::max(1, (f.width + o.max_width - 1) / o.max_width) : 1;
  const int pw = f.width / step, ph = f.height / step;
  const bool colour = o.with_color && f.rgb.size() == f.depth.size() * 3;
  r.width = colour ? 2 * pw : pw;
  r.height = ph;
  r.rgb.assign(size_t(r.width) * r.height * 3, 0);
  const float range = std::max(1e-3f, o.far_m - o.near_m);
  for (int y = 0; y < ph; ++y)
    for (int x = 0; x < pw; ++x) {
      const size_t src = size_t(y * step) * f.width + size_t(x * step);
      uint8_t* p = &r.rgb[(size_t(y) * r.width + x) * 3];
      if (f.depth[src] != 0) depth_colour((f.depth[src] * f.unit_m - o.near_m) / range, p);
      if (colour) std::copy_n(&f.rgb[src * 3], 3, &r.rgb[(size_t(y) * r.width + pw + x) * 3]);
    }
  Canvas canvas{r};
  const int thick = pw >= 320 ? 2 : 1, font = pw >= 320 ? 2 : 1;
  for (const PictureBox& b : f.boxes) {
    if (o.only_track >= 0 && b.track != uint64_t(o.only_track)) continue;
    uint8_t c[3];
    track_colour(b.track, c);
    const int x0 = b.x0 / step, y0 = b.y0 / step, x1 = std::min(pw - 1, b.x1 / step), y1 = std::min(ph - 1, b.y1 / step);
    if (x1 < x0 || y1 < y0) continue;
    for (int panel = 0; panel < (colour ? 2 : 1); ++panel) {
      const int dx = panel * pw;
      canvas.frame(dx + x0, y0, dx + x1, y1, thick, c);
      canvas.number(b.track, dx + x0, std::max(0, y0 - 6 * font - 1), font, c);
    }
  }
  return r;
}

std::string encode_png(const Raster& r) {
  std::string out;
  if (r.rgb.empty()) return out;
  stbi_write_png_to_func(write_to_string, &out, r.width, r.height, 3, r.rgb.data(), r.width * 3);
  return out;
}

}  // namespace actiond::service
