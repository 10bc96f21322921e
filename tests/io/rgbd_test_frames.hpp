#pragma once
// Frames with every field of the .rgbd format filled in, for the rgbd tests.
#include "actiond/io/rgbd_file.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

namespace actiond::test {

inline io::RgbdHeader small_rgbd_header(io::RgbdCodec codec) {
  io::RgbdHeader h;
  h.intrinsics = CameraIntrinsics{40, 30, 50.0, 51.0, 19.5, 14.5};
  h.depth_unit_m = 0.001f;
  h.fps = 25.0;
  h.codec = codec;
  h.zstd_level = 3;
  h.metadata_json = R"({"scene":"test","seed":7})";
  return h;
}

// Smooth depth with noise and holes, textured colour, and (when annotated) two people, instance
// ids, and scene flow with NaN (including a NaN with a payload) where no surface is seen.
inline Frame make_rgbd_frame(const io::RgbdHeader& h, int i, bool annotated) {
  const int w = h.intrinsics.width, ht = h.intrinsics.height;
  std::mt19937 rng(uint32_t(1000 + i));
  std::normal_distribution<float> noise(0.0f, 3.0f);
  Frame f;
  f.timestamp_ns = 1'000'000'000LL + int64_t(i) * 40'000'000LL + (i % 2);
  f.index = uint64_t(i);
  f.depth.resize(w, ht);
  f.depth.unit_m = h.depth_unit_m;
  f.color.resize(w, ht);
  for (int y = 0; y < ht; ++y)
    for (int x = 0; x < w; ++x) {
      const bool hole = (x * 7 + y * 3 + i) % 29 == 0;
      f.depth.data[size_t(y) * w + x] = hole ? 0 : uint16_t(1500 + 20 * x + 5 * y + i + noise(rng));
      uint8_t* c = f.color.at(y, x);
      c[0] = uint8_t(x * 6 + i), c[1] = uint8_t(y * 8), c[2] = uint8_t(rng() & 0xFF);
    }
  if (annotated) {
    f.truth.people.push_back({1, "hand waving", {{0.1f, -0.2f, 2.0f}, {0.3f, 0.4f, 2.1f}}});
    f.truth.people.push_back({7, "", {}});
    f.truth.instance.assign(size_t(w) * ht, 0);
    f.truth.flow.assign(size_t(w) * ht * 3, std::numeric_limits<float>::quiet_NaN());
    for (int y = 5; y < 20; ++y)
      for (int x = 10; x < 25; ++x) {
        const size_t p = size_t(y) * w + x;
        f.truth.instance[p] = x < 18 ? 1 : 7;
        f.truth.flow[3 * p] = 0.01f * x, f.truth.flow[3 * p + 1] = -0.02f * y, f.truth.flow[3 * p + 2] = 0.5f;
      }
    uint32_t payload_nan = 0x7FC0BEEFu;  // a NaN with payload bits
    std::memcpy(&f.truth.flow[3 * 1 + 1], &payload_nan, 4);
    f.truth.flow[3 * 2] = -std::numeric_limits<float>::quiet_NaN();
  }
  return f;
}

// Frame::operator== compares floats, so NaN flow never equals itself: compare the flow bit by bit
// and the rest with operator==.
inline bool bit_identical(const Frame& a, const Frame& b) {
  if (a.truth.flow.size() != b.truth.flow.size()) return false;
  if (!a.truth.flow.empty() &&
      std::memcmp(a.truth.flow.data(), b.truth.flow.data(), a.truth.flow.size() * sizeof(float)) != 0)
    return false;
  Frame a2 = a, b2 = b;
  a2.truth.flow.clear(), b2.truth.flow.clear();
  return a2 == b2;
}

}  // namespace actiond::test
