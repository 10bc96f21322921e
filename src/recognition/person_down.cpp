#include "actiond/recognition/person_down.hpp"

#include "actiond/core/headroom.hpp"

#include <algorithm>

namespace actiond::recognition {

PersonDown::PersonDown(const PersonDownParams& params) : params_(params) {
  tracks_.reserve(2 * kWarmPeople);  // no allocation per frame for the first people (issue #9)
}

PersonDown::State& PersonDown::state(uint64_t track) {
  for (State& s : tracks_)
    if (s.track == track) return s;
  tracks_.push_back(State{});
  tracks_.back().track = track;
  return tracks_.back();
}

void PersonDown::update(double t, uint64_t track, float top, float bottom, std::vector<PersonDownEvent>& out) {
  State& s = state(track);
  const bool low = top < params_.max_top && bottom < params_.max_bottom;
  if (low) {
    s.up_since = -1;
    if (s.since < 0) s.since = t, s.low = 0, s.seen = 0;
    ++s.low, ++s.seen;
    if (!s.alerted && t - s.since >= params_.seconds) {
      s.alerted = true;
      out.push_back({true, track, s.since, t, double(s.low) / double(std::max(1, s.seen))});
    }
    return;
  }
  if (s.since < 0) return;  // up, and not counting
  ++s.seen;
  if (s.up_since < 0) s.up_since = t;
  const double up_for = t - s.up_since;
  if (s.alerted && up_for >= params_.up_s) {
    out.push_back({false, track, s.since, s.up_since, double(s.low) / double(std::max(1, s.seen))});
    s = State{track};
  } else if (!s.alerted && up_for >= params_.reset_s) {
    s = State{track};
  }
}

void PersonDown::forget(double t, uint64_t track, std::vector<PersonDownEvent>& out) {
  const auto it = std::find_if(tracks_.begin(), tracks_.end(), [&](const State& s) { return s.track == track; });
  if (it == tracks_.end()) return;
  if (it->alerted) out.push_back({false, track, it->since, t, double(it->low) / double(std::max(1, it->seen))});
  tracks_.erase(it);
}

bool PersonDown::is_down(uint64_t track) const {
  return std::any_of(tracks_.begin(), tracks_.end(), [&](const State& s) { return s.track == track && s.alerted; });
}

}  // namespace actiond::recognition
