#pragma once
// What the test-only virtual OpenNI2 camera (virtual_camera.cpp) draws, shared with the tests that
// check the frames after recording and playback. Every pixel is a function of the frame number n
// (1, 2, ... from the stream's start) and its position, and n itself is stamped into the first
// pixel of both images: OpenNI2's Recorder renumbers frames and rebases timestamps, so after
// playback the stamp is what tells which frame we are looking at.
#include <cstdint>

namespace actiond::test::virtual_camera {

inline constexpr const char* kUri = "actiond-virtual-camera";  // openni://actiond-virtual-camera
inline constexpr const char* kSerial = "AVC-0001";             // openni://AVC-0001
inline constexpr const char* kName = "actiond virtual camera";
inline constexpr int kFps = 30;
inline constexpr uint64_t kPeriodUs = 1000000 / kFps;  // timestamp of frame n: n * kPeriodUs
// Field of view it reports: not the Kinect's 58.5 x 45.6 degrees, so a test can tell that the
// intrinsics came from the device and not from the fallback.
inline constexpr float kHfovDeg = 62.0f, kVfovDeg = 48.6f;
inline constexpr int kMaxDepthMm = 10000;

// Depth in mm: a ramp that moves 3 px right per frame, 500..4595 mm, with a hole (0 = no
// reading) every 61st pixel of the ramp; pixel (0, 0) holds n.
inline uint16_t depth_at(uint32_t n, int x, int y) {
  if (x == 0 && y == 0) return static_cast<uint16_t>(n);
  const uint32_t v = uint32_t(x) + 3u * n + 2u * uint32_t(y);
  if (v % 61u == 0) return 0;
  return static_cast<uint16_t>(500u + (v * 7u) % 4096u);
}

// Colour RGB: r follows x and n, g follows y and n, b mixes both; pixel (0, 0) is (n low byte,
// n high byte, 0x5a).
inline void color_at(uint32_t n, int x, int y, uint8_t* rgb) {
  if (x == 0 && y == 0) {
    rgb[0] = static_cast<uint8_t>(n & 0xff), rgb[1] = static_cast<uint8_t>((n >> 8) & 0xff), rgb[2] = 0x5a;
    return;
  }
  rgb[0] = static_cast<uint8_t>(x + 5u * n);
  rgb[1] = static_cast<uint8_t>(2 * y + n);
  rgb[2] = static_cast<uint8_t>((x ^ y) + 11u * n);
}

inline uint32_t depth_stamp(const uint16_t* first_pixel) { return first_pixel[0]; }
inline uint32_t color_stamp(const uint8_t* first_pixel) {
  return first_pixel[0] | (uint32_t(first_pixel[1]) << 8);
}

}  // namespace actiond::test::virtual_camera
