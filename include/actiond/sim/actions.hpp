#pragma once
// The actions of the synthetic world: each a kinematically plausible motion, a pure function of
// time (so that it can be evaluated at t +- dt for the true scene flow), varied per actor (style:
// speed 0.7-1.4x, amplitude, posture, handedness, smooth jitter) and per performance (timing,
// direction, repetitions).
//   thesis6 (thesis 6.2.1): standing, hand_waving (right hand), sitting_down, getting_up,
//     pointing (right arm), walking
//   globalcues (thesis chapter 4): + jogging, running, crouching, standing_up
//   IAS-Lab set: + check_watch, cross_arms, scratch_head, kick, punch, turn_around, pick_up,
//     throw_bottom_up, throw_over_head
//   falls (sim/falls.cpp): + falling (forwards, backwards, sideways; from standing, walking or
//     sitting), lying (still, breathing: on the floor after a fall, or on a sofa), lying_down (onto
//     a sofa, controlled) and rising (from lying, back to standing)
#include "actiond/sim/body.hpp"
#include "actiond/sim/random.hpp"

#include <optional>
#include <string>
#include <vector>

namespace actiond::sim {

enum class Action : uint8_t {
  Standing, HandWaving, SittingDown, GettingUp, Pointing, Walking,
  Jogging, Running, Crouching, StandingUp,
  CheckWatch, CrossArms, ScratchHead, Kick, Punch, TurnAround, PickUp, ThrowBottomUp, ThrowOverHead,
  Falling, Lying, LyingDown, Rising,
  kCount
};
constexpr int kActionCount = int(Action::kCount);

// The label string used everywhere ("hand_waving", ...).
const char* action_label(Action a);
std::optional<Action> parse_action(const std::string& label);
// "thesis6", "globalcues", "ias15", "falls" (falling, lying, lying_down, rising), "fallfree" (a
// day without falls: standing, walking, sitting down and getting up, crouching and standing up,
// picking up, lying down on a sofa, lying, rising), "all", or a comma-separated list of labels;
// throws InputError.
std::vector<Action> action_set(const std::string& name);

// Where the body is before and after an action (a scene chains actions whose postures agree).
enum class Posture : uint8_t { Standing, Seated, Crouched, Lying };
Posture posture_before(Action a);
Posture posture_after(Action a);
bool is_locomotion(Action a);  // walking, jogging, running: the person travels

// Per-actor manner of moving.
struct Style {
  float speed = 1.0f;      // 0.7-1.4: gestures take 1/speed as long
  float amplitude = 1.0f;  // 0.8-1.2: size of gestures
  float slouch = 0.0f;     // forward chest pitch (rad)
  float arm_rest_abd = 0.12f, elbow_rest = 0.15f;
  float arm_swing = 1.0f;  // gait arm swing factor
  float cadence = 1.0f;    // gait step-frequency factor
  bool right_handed = true;
  // Smooth jitter channels (rad): head, chest, arms, legs, weight shift.
  SmoothNoise head_yaw, head_pitch, chest_roll, chest_pitch, arm_l, arm_r, elbow_l, elbow_r, sway;
};
Style random_style(Rng& rng, const Actor& actor);

// One performance of an action: everything random about it is drawn here, once.
struct ActionParams {
  Action action = Action::Standing;
  double duration = 3.0;    // s
  float travel_speed = 0;   // m/s (locomotion)
  float curvature = 0;      // 1/m (locomotion paths bend slightly)
  float turn = 0;           // rad (turn_around: +-pi and a bit)
  float aim_yaw = 0, aim_pitch = 0;  // pointing direction relative to the body
  float freq = 2.0f;        // Hz: waving, scratching, punching repetitions per second
  int reps = 1;             // punches
  float depth = 0.5f;       // crouch depth as a fraction of hip height / bend
  float lean = 0.5f;        // trunk lean (rad) at the bottom of a crouch / pick-up / sit
  float seat_height = 0.45f;  // chair seat height (sitting_down, getting_up)
  float t_in = 0.2f, t_out = 0.8f;  // fractions of the duration where the gesture is fully up / starts down
  float phase0 = 0;         // gait phase at the start
  double clock = 0;         // scene time of the start: the style's jitter runs on scene time, so
                            // that it stays continuous from one action to the next
  uint64_t seed = 0;
  // Falls and lying (falling, lying, lying_down, rising share one performance's values, so that
  // the lying and rising after a fall continue its pose).
  uint8_t fall_dir = 0;     // FallDirection
  uint8_t fall_from = 0;    // FallStart
  float fall_start = 0.3f;  // s of the start posture before the body tips
  float fall_time = 0.9f;   // s from tipping to the floor (an inverted pendulum about the feet)
  float surface = 0;        // height of what the person lies on: 0 the floor, > 0 a sofa's seat
  float lie_side = 1;       // lying_down: +1 lies towards the left (+y), -1 towards the right
  float arms_up = 0;        // falling forwards: 0 arms along the body, 1 stretched out ahead
  bool sustain = false;     // locomotion: no slowing down at the end (a walk that ends in a trip)
};
enum class FallDirection : uint8_t { Forwards, Backwards, Left, Right };
enum class FallStart : uint8_t { Standing, Walking, Sitting };
const char* fall_direction_name(uint8_t d);  // "forwards", "backwards", "left", "right"
const char* fall_start_name(uint8_t f);      // "standing", "walking", "sitting"

// Draws the parameters of a performance. `duration_s` > 0 forces a duration (scenes), else the
// action's own range (1-7 s, scaled by the style's speed) is used.
ActionParams random_action_params(Action a, Rng& rng, const Style& style, const Actor& actor, double duration_s = 0);

// The pose at time tau (s) since the start of the performance, in the action's own frame: the
// person starts at the origin facing +x, the floor is z = 0. Locomotion moves the root.
Pose action_pose(const Actor& actor, const Style& style, const ActionParams& p, double tau);

// Where the chair's seat centre must be (action frame, on the floor) for sitting_down / getting_up.
Eigen::Vector2f chair_position(const Actor& actor, const ActionParams& p);
// Where a sofa's seat centre must be (action frame) for lying_down and lying or rising on it; the
// sofa runs along the action frame's y axis, its back rest at -x.
Eigen::Vector2f sofa_position(const Actor& actor, const ActionParams& p);
// The gait phase (rad) at the end of a locomotion performance, so that a fall from walking
// continues the stride.
float gait_phase_at_end(const ActionParams& p);

}  // namespace actiond::sim
