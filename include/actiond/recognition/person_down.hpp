#pragma once
// The person_down rule: an alert when a person has lain on the floor for PersonDownParams::seconds
// (recognition.person_down_s, 3 s by default), and its end when they are up again.
//
// "On the floor" is the global cue of the body's extent (thesis chapter 4's box rules, one more):
// the top of the person's box is low (below max_top: lying; a crouching or seated person keeps
// the head near 1 m) and so is its lowest point (below max_bottom: on the floor, not on a sofa or
// a bed, whose seat is 0.4-0.5 m up). Geometry, not the classifier's label: a lying person does
// not move, so a motion descriptor has little to say about them, while the box does not depend
// on the model. Frames in which a track is not seen neither count nor reset; frames seen up reset
// the count once they last reset_s (a raised arm for a moment does not). Inputs are plain values.
#include "actiond/recognition/params.hpp"

#include <cstdint>
#include <vector>

namespace actiond::recognition {

struct PersonDownEvent {
  bool down = true;      // true: person_down; false: person_up (the alert is over)
  uint64_t track = 0;
  double since = 0;      // s (stream time): when the person went down (the first low frame)
  double t = 0;          // s: when the event was raised (person_up: when they were seen up)
  double confidence = 0; // share of the frames seen low while counting
};

class PersonDown {
 public:
  explicit PersonDown(const PersonDownParams& params);

  // One seen person: box top and bottom above the floor (m). Appends at most one event.
  void update(double t, uint64_t track, float top, float bottom, std::vector<PersonDownEvent>& out);
  // The track ended (lost, or the input ended): an open alert ends with person_up.
  void forget(double t, uint64_t track, std::vector<PersonDownEvent>& out);
  bool is_down(uint64_t track) const;  // the alert is raised for this track

 private:
  struct State {
    uint64_t track = 0;
    double since = -1;     // first low frame of the current count; < 0: not counting
    double up_since = -1;  // first frame seen up in the current run of up frames; < 0: none
    int low = 0, seen = 0;
    bool alerted = false;
  };
  State& state(uint64_t track);
  PersonDownParams params_;
  std::vector<State> tracks_;  // a few people: a vector that keeps its storage
};

}  // namespace actiond::recognition
