#pragma once
// Plain images: 16-bit depth with its unit, RGB8 colour. Row-major, no padding.
#include <cstdint>
#include <vector>

namespace actiond {

struct DepthImage {
  int width = 0;
  int height = 0;
  float unit_m = 0.001f;  // metres per raw unit (Kinect: 1 mm; TUM: 1/5000 m)
  std::vector<uint16_t> data;  // 0 = invalid

  bool empty() const { return data.empty(); }
  void resize(int w, int h) { width = w, height = h, data.assign(size_t(w) * h, 0); }
  uint16_t at(int row, int col) const { return data[size_t(row) * width + col]; }
  float metres(int row, int col) const { return at(row, col) * unit_m; }
  bool operator==(const DepthImage&) const = default;
};

struct ColorImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> data;  // RGB8, 3 bytes per pixel

  bool empty() const { return data.empty(); }
  void resize(int w, int h) { width = w, height = h, data.assign(size_t(w) * h * 3, 0); }
  const uint8_t* at(int row, int col) const { return &data[(size_t(row) * width + col) * 3]; }
  uint8_t* at(int row, int col) { return &data[(size_t(row) * width + col) * 3]; }
  bool operator==(const ColorImage&) const = default;
};

}  // namespace actiond
