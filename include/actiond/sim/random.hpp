#pragma once
// Our own seeded random numbers: identical streams on every compiler and library version (std::
// distributions are not specified bit for bit, so the synthetic world never uses them).
//   splitmix64 expands a seed, xoshiro256** draws; normals are an Irwin-Hall sum of four 16-bit
//   uniforms (mean 0, variance 1, bounded at +-3.46: cheap enough for per-pixel sensor noise).
#include <cmath>
#include <cstdint>

namespace actiond::sim {

inline uint64_t splitmix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// A stable hash of a few integers, for deriving independent streams (per clip, per frame, ...).
inline uint64_t mix_seed(uint64_t a, uint64_t b, uint64_t c = 0, uint64_t d = 0) {
  uint64_t s = a;
  uint64_t h = splitmix64(s);
  s = h ^ b;
  h = splitmix64(s);
  s = h ^ c;
  h = splitmix64(s);
  s = h ^ d;
  return splitmix64(s);
}

class Rng {
 public:
  explicit Rng(uint64_t seed = 1) { reseed(seed); }
  void reseed(uint64_t seed) {
    uint64_t s = seed;
    for (auto& w : s_) w = splitmix64(s);
  }
  uint64_t next() {
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  // [0, 1) with 53 random bits.
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // An integer in [lo, hi].
  int uniform_int(int lo, int hi) { return lo + int(next() % uint64_t(hi - lo + 1)); }
  bool chance(double p) { return uniform() < p; }
  // Approximately standard normal (Irwin-Hall of four uniforms, scaled to unit variance).
  float normal() {
    const uint64_t r = next();
    const float sum = float(r & 0xFFFF) + float((r >> 16) & 0xFFFF) + float((r >> 32) & 0xFFFF) +
                      float((r >> 48) & 0xFFFF);
    // Each term is uniform on [0, 65535]: mean 4 * 32767.5, variance 4 * 65536^2 / 12.
    return (sum - 131070.0f) * (1.0f / 37837.23f);
  }
  float normal(float mean, float sd) { return mean + sd * normal(); }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

// Smooth random jitter: a sum of three sines with random frequencies and phases, so that
// a style's wobble is continuous in time and can be evaluated at any t (the flow needs t +- dt).
struct SmoothNoise {
  float freq[3] = {0, 0, 0};
  float phase[3] = {0, 0, 0};
  float amp = 0;  // peak value is about amp

  SmoothNoise() = default;
  SmoothNoise(Rng& rng, float amplitude, float min_hz, float max_hz) : amp(amplitude) {
    for (int i = 0; i < 3; ++i) {
      freq[i] = float(rng.uniform(min_hz, max_hz));
      phase[i] = float(rng.uniform(0.0, 6.283185307179586));
    }
  }
  float operator()(double t) const {
    if (amp == 0) return 0;
    double s = 0;
    for (int i = 0; i < 3; ++i) s += std::sin(6.283185307179586 * freq[i] * t + phase[i]);
    return float(amp * s / 2.0);
  }
};

}  // namespace actiond::sim
