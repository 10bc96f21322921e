#include "actiond/tracking/tracker.hpp"

#include "actiond/core/headroom.hpp"

#include "actiond/core/log.hpp"
#include "actiond/tracking/hungarian.hpp"

#include <algorithm>

namespace actiond::tracking {

namespace {
constexpr size_t kDeparted = 64;  // departed people remembered at most (the oldest is forgotten)
}  // namespace

const char* to_string(TrackState s) {
  switch (s) {
    case TrackState::Tentative:
      return "tentative";
    case TrackState::Confirmed:
      return "confirmed";
    case TrackState::Lost:
      return "lost";
    case TrackState::Deleted:
      return "deleted";
  }
  return "?";
}

Tracker::Tracker(const TrackingParams& params) : params_(params) {
  // Warm capacity (core/headroom.hpp): kWarmPeople tracks in the pool with room for person clouds
  // of kWarmPoints points, and the per-update arrays for twice as many tracks and detections
  // (tentative tracks and false detections come on top of the people).
  const size_t n = 2 * kWarmPeople;
  largest_cloud_ = kWarmPoints;
  tracks_.reserve(n), spare_.reserve(n + 16), hints_.reserve(n), det_track_.reserve(n);
  cost_.reserve(n * n), revive_cost_.reserve(n * n);
  for (auto* v : {&match_, &revive_match_, &revive_rows_, &revive_cols_}) v->reserve(n);
  taken_.reserve(n), merged_.reserve(n);
  det_appearance_.reserve(n), confirmed_now_.reserve(n), absorbed_.reserve(n), departed_.reserve(kDeparted);
  solver_.reserve(n);
  spare_.resize(kWarmPeople);
  for (Track& tr : spare_) {
    tr.cloud.reserve(kWarmPoints), tr.previous_cloud.reserve(kWarmPoints);
    tr.history.reset(size_t(std::max(1, params_.history_length)));
  }
}

void Tracker::reset() {
  // Every track goes back to the pool, and the pool's person-cloud buffers are made ready for
  // the largest person seen: a restarted stream then allocates nothing for its tracks (a
  // running one gets there as each buffer grows once to 1.5 x the largest cloud).
  for (Track& tr : tracks_) spare_.push_back(std::move(tr));
  const size_t room = largest_cloud_ + largest_cloud_ / 2;
  for (Track& tr : spare_) {
    if (tr.cloud.x.capacity() < largest_cloud_) tr.cloud.reserve(room);
    if (tr.previous_cloud.x.capacity() < largest_cloud_) tr.previous_cloud.reserve(room);
  }
  tracks_.clear(), hints_.clear(), det_track_.clear(), departed_.clear();
  started_ = false;
}

// Deleted tracks leave the list, their buffers (history, person clouds) kept for new tracks.
void Tracker::retire_deleted() {
  size_t kept = 0;
  for (size_t i = 0; i < tracks_.size(); ++i) {
    if (tracks_[i].state == TrackState::Deleted)
      spare_.push_back(std::move(tracks_[i]));
    else if (kept++ != i)
      tracks_[kept - 1] = std::move(tracks_[i]);  // into a moved-from slot: nothing is freed
  }
  tracks_.erase(tracks_.begin() + std::ptrdiff_t(kept), tracks_.end());
}

// A new tentative track for detection j, in the buffers of a retired track when there is one.
void Tracker::start_track(const perception::Detection& d, int j, double t) {
  Track tr;
  if (!spare_.empty()) {
    // The one with the largest buffers: a short-lived track (a tentative one) left small ones.
    auto room = [](const Track& k) { return std::min(k.cloud.x.capacity(), k.previous_cloud.x.capacity()); };
    auto old = std::max_element(spare_.begin(), spare_.end(),
                                [&](const Track& a, const Track& b) { return room(a) < room(b); });
    tr.history = std::move(old->history);
    tr.cloud = std::move(old->cloud), tr.previous_cloud = std::move(old->previous_cloud);
    if (old != spare_.end() - 1) *old = std::move(spare_.back());
    spare_.pop_back();
  }
  tr.id = next_id_++;
  tr.filter = ConstantVelocityFilter(params_.kalman);
  tr.filter.init(d.centroid.head<2>().cast<double>(), d.height);
  tr.state = params_.confirm_hits <= 1 ? TrackState::Confirmed : TrackState::Tentative;
  tr.centroid = d.centroid;
  tr.box = d.box;
  tr.height = d.height;
  tr.confidence = d.confidence;
  tr.histogram = d.histogram;
  tr.appearance = det_appearance_[size_t(j)];
  tr.returned = false;
  tr.hits = tr.total_hits = 1;
  tr.first_seen = tr.last_seen = t;
  tr.detection = j;
  tr.history.reset(size_t(std::max(1, params_.history_length)));
  tr.history.push({t, d.centroid, d.box, d.height});
  tr.previous_cloud.clear();
  copy_largest(d.cloud, tr.cloud, largest_cloud_);
  tr.cloud_time = t;
  tracks_.push_back(std::move(tr));
}

const std::vector<Track>& Tracker::update(const std::vector<perception::Detection>& detections, double t) {
  const double dt = started_ ? std::max(0.0, t - last_t_) : 0.0;
  last_t_ = started_ ? std::max(last_t_, t) : t;
  started_ = true;
  retire_deleted();
  for (Track& tr : tracks_) tr.filter.predict(dt), tr.detection = -1, tr.returned = false;
  det_appearance_.resize(detections.size());
  for (size_t j = 0; j < detections.size(); ++j)
    describe_appearance(detections[j].cloud, detections[j].height, det_appearance_[j]);
  confirmed_now_.clear();

  // Cost of each pair: squared Mahalanobis distance on the floor plus the appearance term; pairs
  // outside the gates are forbidden (a cost no real pair reaches, dropped after the assignment).
  const AssociationParams& ap = params_.association;
  const int nt = int(tracks_.size()), nd = int(detections.size());
  constexpr double kForbidden = 1e9;
  cost_.resize(size_t(nt) * size_t(nd));
  Eigen::Map<Eigen::MatrixXd> cost(cost_.data(), nt, nd);
  for (int i = 0; i < nt; ++i) {
    const Track& tr = tracks_[i];
    for (int j = 0; j < nd; ++j) {
      const perception::Detection& d = detections[j];
      const Eigen::Vector2d z = d.centroid.head<2>().cast<double>();
      const double m2 = tr.filter.mahalanobis2(z);
      const double dist = (z - tr.filter.position()).norm();
      const double app = perception::histogram_distance(tr.histogram, d.histogram);
      const bool gated = m2 > ap.gate_chi2 || dist > ap.max_distance || app > ap.max_appearance;
      // A track that had a detection last frame keeps it before a missed one takes it over.
      const double keep = tr.misses == 0 && tr.total_hits > 1 ? ap.continuity_bonus : 0.0;
      cost(i, j) = gated ? kForbidden : std::max(0.0, m2 + ap.appearance_weight * app - keep);
    }
  }
  std::vector<int>& match = match_;
  solver_.solve(cost, match);
  for (int i = 0; i < nt; ++i)
    if (match[i] >= 0 && cost(i, match[i]) >= kForbidden) match[i] = -1;
  revive(detections, t, match);
  det_track_.assign(nd, -1);
  mark_merged(detections, match);

  const auto log = log::get("tracking");
  for (int i = 0; i < nt; ++i) {
    Track& tr = tracks_[i];
    const int j = match[i];
    if (j >= 0) {
      const perception::Detection& d = detections[j];
      // A person cut by the top of the image is taller than seen: keep the height we know.
      const double height = d.truncated && tr.total_hits > 0 ? tr.filter.height() : d.height;
      // After a long gap the predicted velocity means nothing: start the motion afresh.
      if (tr.misses > params_.kalman_restart_misses)
        tr.filter.init(d.centroid.head<2>().cast<double>(), height);
      else
        tr.filter.update(d.centroid.head<2>().cast<double>(), height);
      tr.detection = j;
      det_track_[j] = i;
      ++tr.hits, ++tr.total_hits, tr.misses = 0;
      tr.last_seen = t;
      if ((tr.state == TrackState::Tentative && tr.hits >= params_.confirm_hits) ||
          tr.state == TrackState::Lost) {
        if (tr.state == TrackState::Tentative) log->info("track {} confirmed", tr.id), confirmed_now_.push_back(i);
        tr.state = TrackState::Confirmed;
      }
      tr.centroid =
          Eigen::Vector3f(float(tr.filter.position().x()), float(tr.filter.position().y()), d.centroid.z());
      tr.box = d.box;
      tr.height = float(tr.filter.height());
      tr.confidence = d.confidence;
      // A detection holding a missed partner shows both people's colours: keep this track's own.
      // The first detections weigh equally (a mean), later ones 0.1: a new track's appearance,
      // compared at confirmation for re-identification, is then that of all its detections.
      if (!merged_[size_t(j)]) {
        tr.histogram.blend(d.histogram, 0.1f);
        tr.appearance.blend(det_appearance_[size_t(j)], std::max(0.1f, 1.0f / float(tr.total_hits)));
      }
      tr.history.push({t, d.centroid, d.box, d.height});
      std::swap(tr.cloud, tr.previous_cloud);
      tr.previous_cloud_time = tr.cloud_time;
      copy_largest(d.cloud, tr.cloud, largest_cloud_);
      tr.cloud_time = t;
    } else {
      tr.hits = 0, ++tr.misses;
      const Eigen::Vector2d p = tr.filter.position();
      tr.centroid.x() = float(p.x()), tr.centroid.y() = float(p.y());
      if (tr.state == TrackState::Tentative) {
        if (tr.misses > params_.tentative_max_misses) tr.state = TrackState::Deleted;
      } else if (t - tr.last_seen > params_.lost_timeout) {
        log->info("track {} deleted (lost {:.1f} s)", tr.id, t - tr.last_seen);
        tr.state = TrackState::Deleted;
        remember(tr);
      } else {
        tr.state = TrackState::Lost;
      }
    }
  }

  reidentify(t);
  drop_absorbed();

  // New tentative tracks from confident unmatched detections away from every track.
  const double sep2 = params_.min_new_separation * params_.min_new_separation;
  for (int j = 0; j < nd; ++j) {
    if (det_track_[j] >= 0) continue;
    const perception::Detection& d = detections[j];
    if (d.confidence < params_.min_confidence) continue;
    const Eigen::Vector2d z = d.centroid.head<2>().cast<double>();
    bool crowded = false;
    for (const Track& tr : tracks_)
      crowded |= tr.state != TrackState::Deleted && (tr.filter.position() - z).squaredNorm() < sep2;
    if (crowded) continue;
    det_track_[j] = int(tracks_.size());
    start_track(d, j, t);
  }

  merge_duplicates();

  hints_.clear();
  for (const Track& tr : tracks_)
    if (tr.active()) hints_.push_back(tr.centroid.head<2>());
  return tracks_;
}

// The second round (AssociationParams::revive_*): unmatched confirmed or lost tracks against the
// unmatched detections, by floor distance to where the track was last seen, gated by a radius
// that grows with the time since, plus the colour distance.
void Tracker::revive(const std::vector<perception::Detection>& detections, double t, std::vector<int>& match) {
  const AssociationParams& ap = params_.association;
  std::vector<char>& taken = taken_;
  taken.assign(detections.size(), 0);
  for (int j : match)
    if (j >= 0) taken[size_t(j)] = 1;
  std::vector<int>&rows = revive_rows_, &cols = revive_cols_;
  rows.clear(), cols.clear();
  rows.reserve(tracks_.size()), cols.reserve(detections.size());  // the first time, once
  for (size_t i = 0; i < tracks_.size(); ++i)
    if (match[i] < 0 && tracks_[i].active() && !tracks_[i].history.empty()) rows.push_back(int(i));
  for (size_t j = 0; j < detections.size(); ++j)
    if (!taken[j]) cols.push_back(int(j));
  if (rows.empty() || cols.empty()) return;
  constexpr double kForbidden = 1e9;
  revive_cost_.resize(rows.size() * cols.size());
  Eigen::Map<Eigen::MatrixXd> cost(revive_cost_.data(), Eigen::Index(rows.size()), Eigen::Index(cols.size()));
  for (size_t r = 0; r < rows.size(); ++r) {
    const Track& tr = tracks_[size_t(rows[r])];
    const Eigen::Vector2f last = tr.history.back().centroid.head<2>();
    const double radius =
        std::min(ap.revive_max_distance, ap.revive_radius + ap.revive_speed * std::max(0.0, t - tr.last_seen));
    for (size_t c = 0; c < cols.size(); ++c) {
      const perception::Detection& d = detections[size_t(cols[c])];
      const double dist = (d.centroid.head<2>() - last).norm();
      const double app = perception::histogram_distance(tr.histogram, d.histogram);
      const bool gated = dist > radius || app > ap.revive_max_appearance;
      cost(Eigen::Index(r), Eigen::Index(c)) = gated ? kForbidden : dist / radius + app;
    }
  }
  std::vector<int>& m = revive_match_;
  solver_.solve(cost, m);
  for (size_t r = 0; r < rows.size(); ++r)
    if (m[r] >= 0 && cost(Eigen::Index(r), m[r]) < kForbidden) match[size_t(rows[r])] = cols[size_t(m[r])];
}

// Merged detections: one that another track took while an active track left unmatched is
// predicted inside its floor box (+ merged_margin): two people close together, detected as one.
// Its track's appearance is not blended with the mixed colours, so that when the people
// separate the appearance term gives each track its own person back.
void Tracker::mark_merged(const std::vector<perception::Detection>& detections, const std::vector<int>& match) {
  merged_.assign(detections.size(), 0);
  const float m = float(params_.association.merged_margin);
  if (m < 0) return;
  for (size_t i = 0; i < tracks_.size(); ++i) {
    if (match[i] >= 0 || !tracks_[i].active()) continue;
    const Eigen::Vector2f p = tracks_[i].filter.position().cast<float>();
    for (size_t k = 0; k < tracks_.size(); ++k) {
      if (match[k] < 0) continue;
      const Eigen::AlignedBox3f& b = detections[size_t(match[k])].box;
      if (p.x() >= b.min().x() - m && p.x() <= b.max().x() + m && p.y() >= b.min().y() - m && p.y() <= b.max().y() + m)
        merged_[size_t(match[k])] = 1;
    }
  }
}

// Two confirmed tracks on one spot for merge_frames frames follow one person: the younger goes.
void Tracker::merge_duplicates() {
  const double d2max = params_.merge_distance * params_.merge_distance;
  for (Track& young : tracks_) {
    if (young.state != TrackState::Confirmed) continue;
    bool close = false;
    for (const Track& old : tracks_)
      close |= old.id < young.id && old.state == TrackState::Confirmed &&
               (old.filter.position() - young.filter.position()).squaredNorm() < d2max;
    young.close_frames = close ? young.close_frames + 1 : 0;
    if (young.close_frames >= params_.merge_frames) {
      log::get("tracking")->info("track {} deleted (a duplicate of an older track)", young.id);
      young.state = TrackState::Deleted;
    }
  }
}

}  // namespace actiond::tracking

namespace actiond::tracking {

// A confirmed track deleted for being lost too long joins the departed, for reidentify().
bool Tracker::remember(const Track& tr) {
  if (params_.reid.timeout <= 0 || tr.history.empty()) return false;
  Departed e{tr.id, tr.last_seen, tr.history.back().centroid.head<2>(), tr.appearance, tr.histogram};
  if (departed_.size() < kDeparted) {
    departed_.push_back(e);
  } else {
    auto oldest = std::min_element(departed_.begin(), departed_.end(),
                                   [](const Departed& a, const Departed& b) { return a.last_seen < b.last_seen; });
    *oldest = e;
  }
  return true;
}

// The tracks confirmed in this update against the lost tracks (not matched now) and the departed:
// within the gates of head height and of floor distance (how far a person may have walked since
// last seen), the nearest in appearance, if no other is within `margin`, gives its id.
void Tracker::reidentify(double t) {
  const ReidParams& rp = params_.reid;
  absorbed_.assign(tracks_.size(), 0);
  // The departed forgotten by now leave.
  for (size_t k = 0; k < departed_.size();)
    if (t - departed_[k].last_seen > rp.timeout)
      departed_[k] = departed_.back(), departed_.pop_back();
    else
      ++k;
  const auto log = log::get("tracking");
  for (int i : confirmed_now_) {
    Track& fresh = tracks_[size_t(i)];
    const Eigen::Vector2f p = fresh.filter.position().cast<float>();
    double best = 2, second = 2;
    int lost = -1, gone = -1;
    auto consider = [&](const Appearance& a, const Eigen::Vector2f& where, double last_seen, int l, int g) {
      const bool gated = std::abs(a.height - fresh.appearance.height) > rp.max_height ||
                         (where - p).norm() > rp.radius + rp.speed * std::max(0.0, t - last_seen);
      const double d = appearance_distance(a, fresh.appearance);
      log->debug("reid: track {} against {} {}: height {:+.2f} m, {:.2f} m away, appearance {:.2f}{}", fresh.id,
                 l >= 0 ? "lost track" : "departed track", l >= 0 ? tracks_[size_t(l)].id : departed_[size_t(g)].id,
                 a.height - fresh.appearance.height, (where - p).norm(), d, gated ? " (gated)" : "");
      if (gated) return;
      if (d < best)
        second = best, best = d, lost = l, gone = g;
      else
        second = std::min(second, d);
    };
    for (size_t k = 0; k < tracks_.size(); ++k) {
      const Track& c = tracks_[k];
      if (c.state == TrackState::Lost && c.detection < 0 && !absorbed_[k] && !c.history.empty())
        consider(c.appearance, c.history.back().centroid.head<2>(), c.last_seen, int(k), -1);
    }
    // A person lost moments ago near here is likelier than one who left long ago: the departed
    // are candidates only when no lost track is (selection scene 802: a lost person's new track
    // took the id of a departed one with a closer colour, 0.15 against 0.26, and both ids went wrong).
    if (best > rp.max_appearance || second - best < rp.margin) {
      best = second = 2, lost = -1;
      for (size_t k = 0; k < departed_.size(); ++k)
        consider(departed_[k].appearance, departed_[k].position, departed_[k].last_seen, -1, int(k));
      if (best > rp.max_appearance || second - best < rp.margin) continue;
    }
    // The old appearance has seen the person longer; the new one only corrects it.
    auto take = [&](const Appearance& a, const perception::ColorHistogram& h) {
      Appearance old = a;
      old.blend(fresh.appearance, 0.25f);
      fresh.appearance = old;
      perception::ColorHistogram oh = h;
      oh.blend(fresh.histogram, 0.25f);
      fresh.histogram = oh;
    };
    if (lost >= 0) {
      Track& old = tracks_[size_t(lost)];
      log->info("track {} is lost track {} (appearance distance {:.2f})", fresh.id, old.id, best);
      fresh.id = old.id, fresh.first_seen = old.first_seen, fresh.total_hits += old.total_hits;
      take(old.appearance, old.histogram);
      absorbed_[size_t(lost)] = 1;
    } else {
      const Departed& e = departed_[size_t(gone)];
      log->info("track {} is departed track {}, back after {:.1f} s (appearance distance {:.2f})", fresh.id, e.id,
                t - e.last_seen, best);
      fresh.id = e.id, fresh.returned = true;
      take(e.appearance, e.histogram);
      departed_[size_t(gone)] = departed_.back(), departed_.pop_back();
    }
  }
}

// The lost tracks whose ids went to new ones leave without a report (their person goes on under
// the same id), and the detections' track indices follow the moves.
void Tracker::drop_absorbed() {
  if (std::find(absorbed_.begin(), absorbed_.end(), 1) == absorbed_.end()) return;
  size_t kept = 0;
  for (size_t i = 0; i < tracks_.size(); ++i) {
    if (absorbed_[i])
      spare_.push_back(std::move(tracks_[i]));
    else if (kept++ != i)
      tracks_[kept - 1] = std::move(tracks_[i]);
  }
  tracks_.erase(tracks_.begin() + std::ptrdiff_t(kept), tracks_.end());
  std::fill(det_track_.begin(), det_track_.end(), -1);
  for (size_t i = 0; i < tracks_.size(); ++i)
    if (tracks_[i].detection >= 0) det_track_[size_t(tracks_[i].detection)] = int(i);
}

}  // namespace actiond::tracking
