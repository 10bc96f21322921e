#pragma once
// Builds the two kinds of synthetic recordings:
//   clips like the thesis data set (6.2.1): one actor, one action, 1-7 s, the actor centred in
//     view with the feet visible, 2-4 m from a camera at 1.0-2.5 m with a per-session tilt and a
//     little mounting jitter per recording;
//   continuous scenes: K people who each perform a sequence of actions from a set, move
//     independently through a furnished room, cross and occlude each other, leave and enter the view.
#include "actiond/sim/scene.hpp"

#include <string>
#include <vector>

namespace actiond::sim {

// One actor's recording session: the room, furniture and camera mounting shared by its clips.
struct Session {
  Actor actor;
  Style style;
  Scene base;           // room, furniture, light (no people)
  float rig_height = 1.6f, rig_tilt = 0.2f;
};
Session make_session(uint64_t seed, int actor_index, const CameraIntrinsics& k);

// A segmented clip: the session's actor doing one action (person id 1).
Scene make_clip(const Session& session, Action action, uint64_t clip_seed);

// Plans people's timelines for a continuous scene; can extend them later (live, endless scenes).
class ScenePlanner {
 public:
  // in_view: every chair, start and walking target lies where a person is wholly in the image
  // (for benchmarks that want K people in view all the time); off, people also leave the view.
  // falls_per_min > 0: each person falls now and then (a Poisson process of that rate per
  // minute; from standing, from a walk or off a chair), lies on the floor 5-20 s and gets up.
  ScenePlanner(uint64_t seed, int people, std::vector<Action> actions, const CameraIntrinsics& k,
               bool in_view = false, double falls_per_min = 0);
  // The scene (room, furniture, camera, people with empty timelines).
  Scene& scene() { return scene_; }
  // Appends actions until every timeline reaches time t.
  void plan_until(double t);
  // Extends the timelines of `scene` (a copy of this planner's scene) to t.
  void extend(Scene& scene, double t);

 private:
  struct PersonState {
    Rng rng{1};
    Eigen::Vector2f pos{0, 0};
    float heading = 0;
    Posture posture = Posture::Standing;
    double cursor = 0;
    int chair = -1;
    ActionParams last;
    Eigen::Vector2f last_origin{0, 0};
    float last_heading = 0;
    Rng fall_rng{2};      // falls draw from their own stream: scenes without falls do not change
    double next_fall = 1e18;  // scene time of this person's next fall
  };
  void plan_one(size_t i);
  void append(size_t i, ActionSegment seg);
  bool plan_fall(size_t i);
  bool plan_sofa(size_t i, Action a);
  bool landing_free(const Eigen::Vector2f& origin, float heading, uint8_t dir) const;
  Eigen::Vector2f random_spot(Rng& rng) const;
  bool wholly_in_view(const Eigen::Vector2f& p) const;
  bool in_set(Action a) const;

  Scene scene_;
  std::vector<Action> actions_;
  std::vector<PersonState> state_;
  struct Chair {
    Eigen::Vector2f seat;
    float yaw;
    float seat_height;
  };
  std::vector<Chair> chairs_;
  bool in_view_ = false;
  double falls_per_min_ = 0;
  // The sofa (lying_down needs one): seat centre, yaw, seat height; who lies on it when.
  bool has_sofa_ = false;
  Chair sofa_{};
  std::vector<std::pair<double, double>> sofa_busy_;
  float view_near_ = 0;  // in_view: the nearest distance at which the tallest person fits
  std::vector<Eigen::Vector3f> obstacles_;  // x, y, radius: furniture footprints targets avoid
};

}  // namespace actiond::sim
