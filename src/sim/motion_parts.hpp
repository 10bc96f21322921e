#pragma once
// Pieces of motion the actions share (src/sim/actions.cpp defines them, src/sim/falls.cpp uses
// them too): easing curves, the resting pose with its jitter, ground contact, leg IK, gait and
// the chair transitions. Private to the sim module.
#include "actiond/sim/actions.hpp"

#include <initializer_list>

namespace actiond::sim::detail {

constexpr float kPi = 3.14159265358979f;
constexpr float deg(float d) { return d * kPi / 180.0f; }

float smoothstep(float e0, float e1, float x);
float envelope(float x, float a0, float a1, float b0, float b1);  // up over [a0, a1], down over [b0, b1]
float lerp(float a, float b, float w);
struct Key {
  float x, v;
};
float track(float x, std::initializer_list<Key> keys);  // Catmull-Rom keyframed curve
void blend_limb(Limb& l, const Limb& target, float w);

// Standing still, with weight shift, breathing and small head and arm motions (t: scene time).
Pose rest_pose(const Style& s, double t);
// Puts the lowest sole on the floor.
void ground_contact(const Actor& a, Pose& p, float lift = 0.0f);
// Legs by inverse kinematics with the feet planted at (foot_x, +-stance), flat on the floor.
void planted_legs(const Actor& a, Pose& p, float foot_x);
float flat_ankle(const Pose& p, const Limb& leg);
Pose gait(const Actor& a, const Style& s, const ActionParams& p, double tau);
// The seated hip point (forward, up) of sitting_down and its transition (down or up).
Eigen::Vector2f seated_hip(const Actor& a, const ActionParams& p);
Pose sit_transition(const Actor& a, const Style& s, const ActionParams& p, double tau, bool down);

// Falls, lying, lying down on a sofa and rising (falls.cpp).
Pose fall_pose(const Actor& a, const Style& s, const ActionParams& p, double tau);
Pose lying_pose(const Actor& a, const Style& s, const ActionParams& p, double tau);
Pose lie_down_pose(const Actor& a, const Style& s, const ActionParams& p, double tau);
Pose rising_pose(const Actor& a, const Style& s, const ActionParams& p, double tau);

}  // namespace actiond::sim::detail
