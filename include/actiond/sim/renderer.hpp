#pragma once
// Ray casting of a scene into an ideal (noise-free) camera: per pixel the depth along the optical
// axis, who is seen (person id, primitive), the shaded colour, the cosine of incidence, the
// infrared dropout chance and the true 3D velocity of the surface point.
// Speed: the room and furniture are cast once per scene (prepare_static); per frame only the
// people are cast, each primitive over the pixels of its projected bounding box with a z-buffer.
#include "actiond/core/camera_intrinsics.hpp"
#include "actiond/sim/scene.hpp"

#include <cstdint>
#include <vector>

namespace actiond::sim {

struct RenderBuffers {
  int width = 0, height = 0;
  std::vector<float> z;          // depth along the optical axis (m); +inf = nothing
  std::vector<uint16_t> owner;   // 0 = scenery, else person id
  std::vector<float> color;      // 3 per pixel, linear [0, 1]
  std::vector<float> incidence;  // cos of the angle between the ray and the surface normal
  std::vector<float> ir_dropout; // probability of no depth return (material)
  std::vector<float> flow;       // 3 per pixel, m/s, camera frame (0 on scenery)
  void resize(int w, int h);
};

// A person's body evaluated at one instant, in the camera frame (joints and the ground truth).
struct PersonSnapshot {
  uint16_t id = 0;
  const char* action = "";
  std::array<Eigen::Vector3f, kJointCount> joints;  // camera frame
};

class Renderer {
 public:
  explicit Renderer(const CameraIntrinsics& k);
  // Casts the room and furniture (static: cached until the next call).
  void prepare_static(const Scene& scene);
  // Casts the people at time t; the velocity is the central difference of each segment's
  // transform over t +- flow_dt (analytic motion, not image differences).
  void render(const Scene& scene, double t, double flow_dt = 1e-3);
  const RenderBuffers& buffers() const { return buf_; }
  const std::vector<PersonSnapshot>& people() const { return people_; }
  const CameraIntrinsics& intrinsics() const { return k_; }

 private:
  CameraIntrinsics k_;
  std::vector<float> ray_x_, ray_y_;  // (u - cx) / fx, (v - cy) / fy
  RenderBuffers static_, buf_;
  std::vector<uint8_t> prim_;  // primitive index per person pixel
  std::vector<PersonSnapshot> people_;
};

}  // namespace actiond::sim
