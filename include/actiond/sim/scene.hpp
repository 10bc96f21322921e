#pragma once
// A synthetic scene: a room (floor, walls, ceiling), furniture (chairs, a table, a cabinet), people
// who each follow a timeline of actions, and the camera rig. Pure description: evaluating a
// person's pose at any time t is a function call (no state), which the renderer and the ground
// truth both use.
//   World frame: z up, floor z = 0, the camera stands at x = y = 0 and looks along +y (yawed).
#include "actiond/core/camera_intrinsics.hpp"
#include "actiond/sim/actions.hpp"
#include "actiond/sim/body.hpp"

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace actiond::sim {

// An oriented box (furniture parts): centre, yaw about z, half extents.
struct Box {
  Eigen::Vector3f center{0, 0, 0};
  float yaw = 0;
  Eigen::Vector3f half{0.1f, 0.1f, 0.1f};
  Material material;
};

// An axis-aligned room around the camera (the camera is inside it).
struct Room {
  float x_min = -3, x_max = 3, y_min = -0.5f, y_max = 6, height = 2.8f;
  Material floor, wall, ceiling;
};

// The camera mounting: height above the floor, tilt down, small roll and yaw (mounting jitter).
struct CameraRig {
  float height = 1.6f;  // m
  float tilt = 0.2f;    // rad, downwards
  float roll = 0, yaw = 0;
  CameraIntrinsics intrinsics;
  Eigen::Isometry3f world_from_camera() const;
  // The floor in camera coordinates: n . p + d = 0 (n unit, pointing up, d = height).
  Eigen::Vector4f ground_plane_camera() const;
};

// One action of a person's timeline, placed in the world.
struct ActionSegment {
  ActionParams params;
  double start = 0;                   // s (scene time)
  Eigen::Vector2f origin{0, 0};       // world position of the action frame
  float heading = 0;                  // world yaw of the action frame (0 = facing +x)
  double blend = 0;                   // s: blend from the previous segment's last pose
  double end() const { return start + params.duration; }
};

struct Person {
  uint16_t id = 1;  // instance id in the ground truth (1..K)
  Actor actor;
  Style style;
  std::vector<ActionSegment> timeline;

  // The world pose at scene time t (clamped to the timeline).
  Pose pose(double t) const;
  // The label at time t ("" past the end of the timeline).
  const char* action_at(double t) const;
  // The segment at time t (null past the end of the timeline).
  const ActionSegment* segment_at(double t) const;
  double end() const { return timeline.empty() ? 0.0 : timeline.back().end(); }
  // The world pose of one segment at its local time tau (no blending).
  Pose segment_pose(size_t i, double tau) const;
};

struct Scene {
  Room room;
  std::vector<Box> furniture;
  std::vector<Person> people;
  CameraRig camera;
  Eigen::Vector3f light_dir{0.3f, -0.5f, 1.0f};  // world, towards the light
  float ambient = 0.45f;
  double duration = 0;  // s; 0 = endless (live sources extend timelines as they go)
};

// Furniture builders (boxes appended to `out`): a chair with its seat centre at (x, y) facing
// `yaw` (the direction a seated person looks), and a table.
void add_chair(std::vector<Box>& out, Eigen::Vector2f seat_center, float yaw, float seat_height, const Material& m);
void add_table(std::vector<Box>& out, Eigen::Vector2f center, float yaw, const Material& m);
void add_cabinet(std::vector<Box>& out, Eigen::Vector2f center, float yaw, const Material& m);
// A sofa (seat, back rest, arm rests) 2.2 m long: seat centre at (x, y), `yaw` the way a sitter
// looks, the length across it; the seat's top at seat_height (what a person lies on).
void add_sofa(std::vector<Box>& out, Eigen::Vector2f seat_center, float yaw, float seat_height, const Material& m);

// A random room (size, colours, textures) and light.
void random_room(Scene& scene, Rng& rng, float depth_m, float half_width_m);
// A random camera mounting: height, tilt and jitter (a thesis-style rig gets small jitter).
CameraRig random_rig(Rng& rng, const CameraIntrinsics& k, float height, float tilt);

}  // namespace actiond::sim
