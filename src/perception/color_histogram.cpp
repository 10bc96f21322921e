#include "actiond/perception/color_histogram.hpp"

namespace actiond::perception {

void ColorHistogram::normalise() {
  float sum = 0;
  for (float v : bins) sum += v;
  if (sum <= 0) return;
  for (float& v : bins) v /= sum;
}

void ColorHistogram::blend(const ColorHistogram& other, float rate) {
  if (other.empty()) return;
  if (empty()) {
    bins = other.bins;
    return;
  }
  for (int i = 0; i < kBins; ++i) bins[i] += rate * (other.bins[i] - bins[i]);
}

bool ColorHistogram::empty() const {
  for (float v : bins)
    if (v > 0) return false;
  return true;
}

float histogram_distance(const ColorHistogram& a, const ColorHistogram& b) {
  if (a.empty() || b.empty()) return 1.0f;
  float bc = 0;
  for (int i = 0; i < ColorHistogram::kBins; ++i) bc += std::sqrt(a.bins[i] * b.bins[i]);
  return std::sqrt(std::max(0.0f, 1.0f - bc));
}

}  // namespace actiond::perception
