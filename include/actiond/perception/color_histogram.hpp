#pragma once
// A person's appearance for data association: a normalised 4x4x4 RGB histogram and its
// Bhattacharyya distance (0 = the same colours, 1 = nothing in common).
#include <array>
#include <cmath>
#include <cstdint>

namespace actiond::perception {

struct ColorHistogram {
  static constexpr int kBinsPerChannel = 4;
  static constexpr int kBins = kBinsPerChannel * kBinsPerChannel * kBinsPerChannel;
  std::array<float, kBins> bins{};

  static int bin(uint8_t r, uint8_t g, uint8_t b) { return (r >> 6) * 16 + (g >> 6) * 4 + (b >> 6); }
  void clear() { bins.fill(0.0f); }
  void add(uint8_t r, uint8_t g, uint8_t b, float w = 1.0f) { bins[bin(r, g, b)] += w; }
  // Scales the bins to sum 1 (an empty histogram stays empty).
  void normalise();
  // Moves towards `other` by `rate` (both normalised): a track's running appearance.
  void blend(const ColorHistogram& other, float rate);
  bool empty() const;
};

// Bhattacharyya (Hellinger) distance sqrt(1 - sum sqrt(p q)); 1 when either is empty.
float histogram_distance(const ColorHistogram& a, const ColorHistogram& b);

}  // namespace actiond::perception
