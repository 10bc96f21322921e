#pragma once
// The articulated body of a synthetic person: a 20-joint skeleton (the Kinect SDK v1 joint set),
// 16 rigid segments and 17 primitives (ellipsoids and capsules) attached to them, with the actor's
// proportions, girth and clothing.
//   Body frame: x forward, y left, z up (metres). World frame: z up, floor at z = 0.
// Every surface point is rigidly attached to one segment, so the true velocity of a point is the
// derivative of its segment's transform (this is how the ground-truth scene flow is computed).
#include "actiond/sim/random.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <string>

namespace actiond::sim {

enum Joint : int {
  HipCenter, Spine, ShoulderCenter, Head,
  ShoulderLeft, ElbowLeft, WristLeft, HandLeft,
  ShoulderRight, ElbowRight, WristRight, HandRight,
  HipLeft, KneeLeft, AnkleLeft, FootLeft,
  HipRight, KneeRight, AnkleRight, FootRight,
  kJointCount
};
// "hip_center", "spine", ... in the order of Joint (the order of PersonTruth::joints).
const char* joint_name(int joint);

enum Segment : int {
  SegPelvis, SegAbdomen, SegChest, SegHead,
  SegUpperArmL, SegForearmL, SegHandL, SegUpperArmR, SegForearmR, SegHandR,
  SegThighL, SegShankL, SegFootL, SegThighR, SegShankR, SegFootR,
  kSegmentCount
};

// Surface appearance: a base colour, a second colour and a pattern evaluated in the segment's
// own coordinates (so that the texture moves with the body, as cloth does).
enum class Pattern : uint8_t { Plain, Stripes, Checks, Speckle, Tiles, Wood };
struct Material {
  Eigen::Vector3f base{0.5f, 0.5f, 0.5f};  // linear RGB in [0, 1]
  Eigen::Vector3f second{0.4f, 0.4f, 0.4f};
  Pattern pattern = Pattern::Plain;
  float scale = 0.05f;         // pattern period (m)
  float ir_dropout = 0.0f;     // probability that the depth sensor gets no return (dark hair)
};
// The colour of a material at a point given in the surface's own coordinates.
Eigen::Vector3f material_color(const Material& m, const Eigen::Vector3f& local);

enum class PrimitiveKind : uint8_t { Ellipsoid, Capsule };
enum class Garment : uint8_t { Skin, Head, Shirt, Trousers, Shoes };
struct BodyPrimitive {
  PrimitiveKind kind = PrimitiveKind::Ellipsoid;
  Segment segment = SegPelvis;
  Garment garment = Garment::Skin;
  Eigen::Vector3f a{0, 0, 0};      // ellipsoid centre or capsule start (segment frame)
  Eigen::Vector3f b{0, 0, 0};      // capsule end
  Eigen::Vector3f radii{0, 0, 0};  // ellipsoid semi-axes along the segment axes; capsule: radii.x()
};

// One synthetic actor: body measurements and clothing (thesis 6.2.1: six actors; we draw many).
struct Actor {
  std::string name = "a01";
  float height = 1.75f;  // m, 1.50-1.95
  float girth = 1.0f;    // 0.85 (slim) - 1.3 (heavy): scales torso and limb radii
  float leg_scale = 1.0f, arm_scale = 1.0f, shoulder_scale = 1.0f, hip_scale = 1.0f, head_scale = 1.0f;
  bool right_handed = true;
  bool long_sleeves = true;
  bool long_hair = false;
  Material skin, hair, shirt, trousers, shoes;

  // Segment lengths and offsets (m), derived from height and proportions (Winter's ratios).
  float thigh() const { return 0.245f * height * leg_scale; }
  float shank() const { return 0.246f * height * leg_scale; }
  float ankle_height() const { return 0.039f * height; }
  float abdomen() const { return 0.10f * height; }
  float chest() const { return 0.188f * height; }
  float upper_arm() const { return 0.186f * height * arm_scale; }
  float forearm() const { return 0.146f * height * arm_scale; }
  float shoulder_half() const { return (0.105f + 0.035f * (girth - 1.0f)) * height * shoulder_scale; }
  float hip_half() const { return 0.052f * height * hip_scale; }
  // Standing hip joint height above the floor.
  float hip_height() const { return thigh() + shank() + ankle_height(); }
};

// Draws an actor: height 1.50-1.95 m, girth, proportions, skin / hair / clothing colours with
// patterns, handedness (85 % right-handed).
Actor random_actor(Rng& rng, const std::string& name);

// The primitives of an actor's body (17: pelvis, abdomen, chest, neck+head, arms, hands, legs, feet).
std::array<BodyPrimitive, 17> body_primitives(const Actor& actor);
// Colour and depth dropout of an actor's surface at a point in its segment's coordinates (the
// head primitive carries hair, face and eyes).
struct SurfaceLook {
  Eigen::Vector3f color;
  float ir_dropout;
};
SurfaceLook body_look(const Actor& actor, const BodyPrimitive& prim, const Eigen::Vector3f& local);

// Joint angles (radians) and the root. Limb angles are relative to the parent segment:
//   arm: R = R_chest * Ry(-flex) * Rx(side * abd) * Rz(side * twist); forearm = R * Ry(-elbow)
//   leg: R = R_pelvis * Ry(-flex) * Rx(side * abd) * Rz(side * twist); shank = R * Ry(+knee)
//   foot: R_shank * Ry(-ankle) (ankle > 0 lifts the toes); side = +1 left, -1 right.
// Positive flex raises a limb forward, positive abd moves it outward.
struct Limb {
  float flex = 0, abd = 0, twist = 0, bend = 0, end = 0;  // bend = elbow / knee, end = wrist / ankle
};
struct Pose {
  Eigen::Vector3f root{0, 0, 0};  // hip centre, world frame (or action-local frame before placement)
  float yaw = 0;                  // heading about world z; 0 faces world +x
  float pelvis_pitch = 0, pelvis_roll = 0;
  float spine_pitch = 0, spine_roll = 0, spine_yaw = 0;
  float chest_pitch = 0, chest_roll = 0, chest_yaw = 0;
  float neck_pitch = 0, neck_roll = 0, neck_yaw = 0;
  std::array<Limb, 2> arm{}, leg{};  // [0] left, [1] right
};
Pose blend(const Pose& a, const Pose& b, float w);  // (1 - w) a + w b, yaw the short way round

// Segment transforms (world from segment) and joint positions for a pose.
struct BodyState {
  std::array<Eigen::Isometry3f, kSegmentCount> segment;
  std::array<Eigen::Vector3f, kJointCount> joint;
};
BodyState forward_kinematics(const Actor& actor, const Pose& pose);
// The lowest point of the soles (world z) for a pose: ground contact puts it on the floor.
float sole_height(const Actor& actor, const BodyState& state);
// The lowest point of the whole body's surface (world z): what rests on the floor when the body
// is not on its feet (a fall, lying).
float lowest_point(const Actor& actor, const BodyState& state);

// Planar two-link leg inverse kinematics in the sagittal plane of the pelvis: thigh and shank
// angles (from straight down, positive forward) that put the ankle at `ankle` given the hip at
// `hip` (both (forward, up)); the knee bends forward. Unreachable targets stretch the leg.
Eigen::Vector2f leg_ik(const Actor& actor, const Eigen::Vector2f& hip, const Eigen::Vector2f& ankle);

}  // namespace actiond::sim
