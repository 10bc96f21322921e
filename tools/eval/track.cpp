// actiond-eval track: people detection and tracking against the ground truth of a synthetic
// recording (actiond-synth scene: per-pixel instance ids, per-person joints in Frame::truth).
//   actiond-eval track --input FILE.rgbd [--config FILE.toml] [--frames N] [--json FILE] [--verbose] [--misses]
//
// What is counted (documented in README, "People detection and tracking"):
// - A person is "visible" in a frame when at least half of it is seen. The full silhouette is
//   not in the file, so we use a proxy: a person's visible pixel count times its median depth
//   squared (an area in m^2 times fx fy, invariant to distance) against the largest value this
//   person reaches in the whole recording; visible = at least half of that largest value.
// - A detection belongs to the person whose instance id holds the majority (>= 50 %) of its
//   pixels; otherwise it is a false positive. Several detections of one person: one true
//   positive, the rest false positives. Detections of persons less than half visible are not
//   counted either way.
// - Tracking (CLEAR MOT): the tracker's output in a frame is its confirmed tracks that have a
//   detection in this frame, each standing for its detection's person. MOTA = 1 - (misses +
//   false positives + id switches) / visible persons. An id switch: a person is covered by
//   another track id than the last one that covered it (in any earlier frame). When several
//   tracks cover one person, the one that covered it last keeps it (CLEAR MOT keeps a valid
//   correspondence); the others are false positives.
// - Identity (Ristani et al. 2016, IDF1): every person is matched to at most one track id, and
//   every track id to at most one person, so as to maximise the person-frames the matched track
//   covers (IDTP; Hungarian algorithm). IDFP = track-frames output - IDTP, IDFN = visible
//   person-frames - IDTP; IDP = IDTP / (IDTP + IDFP), IDR = IDTP / (IDTP + IDFN), IDF1 = 2 IDTP /
//   (2 IDTP + IDFP + IDFN). The track-frames are those of CLEAR MOT above (confirmed, with a
//   detection; of a person not barely visible).
// - Fragmentations: a visible person covered, then not covered in a later frame where it is
//   visible, then covered again (by any track).
// - Tracks: the distinct confirmed track ids that covered somebody or nobody at least once.
// - Position error: floor distance between a track's filtered position and the person's
//   hip_center joint (joint 0), both in the estimated ground frame.
// - Also printed: recall over the visible person-frames whose head joint projects into the image
//   (people closer than ~2 m to a camera at 2-2.5 m have their head cut off), and by action.
#include "actiond/app/config.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/io/rgbd_file.hpp"
#include "actiond/perception/perception_stage.hpp"
#include "actiond/tracking/hungarian.hpp"
#include "actiond/tracking/tracker.hpp"
#include "common/subcommands.hpp"
#include "common/truth.hpp"
#include "eval/common.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

using namespace actiond;

namespace {

struct PersonView {
  int pixels = 0;
  float median_z = 0;
  double area() const { return double(pixels) * median_z * median_z; }
};

// Visible pixels and median depth per instance id.
std::map<uint16_t, PersonView> views(const Frame& f, std::vector<std::vector<float>>& scratch) {
  std::map<uint16_t, PersonView> out;
  if (f.truth.instance.size() != f.depth.data.size()) return out;
  scratch.clear();
  std::map<uint16_t, size_t> slot;
  for (size_t i = 0; i < f.truth.instance.size(); ++i) {
    const uint16_t id = f.truth.instance[i];
    if (id == 0 || f.depth.data[i] == 0) continue;
    auto [it, fresh] = slot.emplace(id, scratch.size());
    if (fresh) scratch.emplace_back();
    scratch[it->second].push_back(f.depth.data[i] * f.depth.unit_m);
  }
  for (auto [id, s] : slot) {
    auto& z = scratch[s];
    std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
    out[id] = {int(z.size()), z[z.size() / 2]};
  }
  return out;
}

// Why each visible person of this frame has no detection (--misses): where its pixels went. The
// grid's sources index the cloud, which covers the whole image when no region of interest is set.
void explain_misses(const Frame& f, size_t frame, double t, const perception::PerceptionStage& stage,
                    const std::vector<perception::Detection>& dets, const std::vector<uint16_t>& det_owner,
                    const std::map<uint16_t, bool>& visible, const std::map<uint16_t, int>& found) {
  const auto& inst = f.truth.instance;
  if (size_t(stage.cloud().width) * size_t(stage.cloud().height) != inst.size()) return;
  const auto& clusters = stage.clusters();
  const auto& voxels = stage.voxels();
  // Sampled pixels (the grid's sources) per cluster and person.
  std::vector<std::map<uint16_t, int>> in_cluster(clusters.size());
  for (size_t c = 0; c < clusters.size(); ++c)
    for (uint32_t v : clusters[c])
      for (uint32_t src : voxels.sources(v))
        if (inst[src]) ++in_cluster[c][inst[src]];
  for (auto [id, vis] : visible) {
    if (!vis || found.count(id)) continue;
    std::string action = "?";
    for (const auto& p : f.truth.people)
      if (p.id == id) action = p.action.empty() ? "(none)" : p.action;
    int best_c = -1, best_n = 0;
    for (size_t c = 0; c < clusters.size(); ++c)
      if (auto it = in_cluster[c].find(id); it != in_cluster[c].end() && it->second > best_n)
        best_n = it->second, best_c = int(c);
    std::string where = "in no cluster";
    if (best_c >= 0) {
      where = "in cluster " + std::to_string(best_c) + " (" + std::to_string(clusters[size_t(best_c)].size()) +
              " voxels; sampled pixels:";
      for (auto [o, n] : in_cluster[size_t(best_c)]) where += " person " + std::to_string(o) + " " + std::to_string(n);
      where += ")";
    }
    std::string held;
    for (size_t j = 0; j < dets.size(); ++j) {
      int n = 0;
      for (uint32_t px : dets[j].pixels) n += px < inst.size() && inst[px] == id;
      if (n == 0) continue;
      held += " | detection " + std::to_string(j) + " of person " + std::to_string(det_owner[j]) + ": " +
              std::to_string(n) + " of its " + std::to_string(dets[j].pixels.size()) + " pixels" +
              (dets[j].truncated ? " (truncated)" : "") + ", height " + std::to_string(dets[j].height).substr(0, 4) +
              " m, floor width " +
              std::to_string(std::max(dets[j].box.sizes().x(), dets[j].box.sizes().y())).substr(0, 4) + " m";
    }
    std::fprintf(stderr, "miss frame %zu t %.2f: person %u (%s) %s%s\n", frame, t, unsigned(id), action.c_str(),
                 where.c_str(), held.empty() ? " | in no detection" : held.c_str());
  }
  // False positives: detections of nobody (no person holds half of their pixels) and second
  // detections of one person.
  std::map<uint16_t, int> seen;
  for (size_t j = 0; j < dets.size(); ++j) {
    const uint16_t o = det_owner[j];
    if (o != 0 && (!visible.count(o) || !visible.at(o))) continue;  // not counted either way
    if (o != 0 && seen[o]++ == 0) continue;
    std::map<uint16_t, int> votes;
    for (uint32_t px : dets[j].pixels)
      if (px < inst.size()) ++votes[inst[px]];
    std::string mix;
    for (auto [id, n] : votes) mix += " " + (id ? "person " + std::to_string(id) : std::string("background")) + " " + std::to_string(n);
    const auto& d = dets[j];
    std::fprintf(stderr,
                 "fp frame %zu t %.2f: detection %zu (%s) at %.2f %.2f, height %.2f m, floor %.2f x %.2f m, "
                 "%d voxels, confidence %.2f%s; pixels:%s\n",
                 frame, t, j, o ? "a second one of a person" : "of nobody", d.centroid.x(), d.centroid.y(), d.height,
                 d.box.sizes().x(), d.box.sizes().y(), d.voxels, d.confidence, d.truncated ? ", truncated" : "",
                 mix.c_str());
  }
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * (v.size() - 1) + 0.5))];
}

// The command line.
struct TrackEvalArgs {
  std::string input, config, json_out;
  long max_frames = -1;
  bool verbose = false, misses = false;
};

void add_track_eval_options(CLI::App& app, TrackEvalArgs& o) {
  app.add_option("--input", o.input, "a recording with ground truth (actiond-synth scene)")->required();
  app.add_option("--config", o.config, "config file (default: the built-in defaults)");
  app.add_option("--frames", o.max_frames, "at most N frames")->check(actiond::tools::at_least(0L));
  app.add_option("--json", o.json_out, "also write the figures as JSON");
  app.add_flag(
      "--verbose", o.verbose,
      "every id switch on stderr (frame, person, old and new track, swap or new track), and for each "
      "track the frames it covered each person and nobody");
  app.add_flag(
      "--misses", o.misses,
      "every missed visible person on stderr, with the cluster and the detections that hold its pixels "
      "(in no cluster, in a cluster but no detection, or in another's detection), and every false "
      "positive detection with the people (or background) of its pixels");
}


// Every count of the run (what each is: the top of this file).
struct TrackTally {
  long tp = 0, fp = 0, fn = 0, visible_total = 0, ignored = 0;
  long mot_fn = 0, mot_fp = 0, idsw = 0, mot_tp = 0, idsw_swap = 0, idsw_new = 0;
  long ground_frames = 0;
  long head_visible = 0, head_found = 0;  // visible person-frames with the head in the image
  std::map<std::string, std::pair<long, long>> by_action;  // visible person-frames, detected
  std::vector<double> pos_err, det_err, ground_height_err, ground_angle_err;
  std::map<uint16_t, uint64_t> last_track;
  std::map<std::pair<uint16_t, uint64_t>, long> co_frames;  // (person, track id) -> frames covered
  std::map<uint64_t, long> track_frames;                    // track id -> frames output
  std::map<uint16_t, int> track_status;  // person -> 1 covered, 2 interrupted after a cover
  long frags = 0;
};

// One frame's truth and whom its detections belong to.
struct FrameTruth {
  size_t index = 0;
  double t = 0, since_start = 0;  // stream time, and since the first frame
  std::map<uint16_t, bool> visible;
  std::map<uint16_t, Eigen::Vector2f> truth_xy;  // hip centre on the floor
  std::vector<uint16_t> det_owner;               // per detection: its person, or 0
  std::map<uint16_t, int> found;                 // person -> detections of it
};

// The truth plane from the generator's metadata, when present (else zero).
Eigen::Vector4f truth_plane_of(const io::RgbdReader& reader) {
  Eigen::Vector4f truth_plane(0, 0, 0, 0);
  try {
    const auto meta = nlohmann::json::parse(reader.header().metadata_json);
    const auto& g = meta.at("camera").at("ground_plane_camera");
    truth_plane = Eigen::Vector4f(g[0], g[1], g[2], g[3]);
  } catch (const std::exception&) {
  }
  return truth_plane;
}

// Pass 1: each person's largest visible area (the "full silhouette" proxy).
std::map<uint16_t, double> full_areas(io::RgbdReader& reader, size_t n, const std::string& input, Frame& f,
                                      std::vector<std::vector<float>>& scratch) {
  std::map<uint16_t, double> full_area;
  bool has_truth = false;
  for (size_t i = 0; i < n; ++i) {
    reader.read(i, f);
    has_truth |= !f.truth.instance.empty();
    for (auto [id, v] : views(f, scratch)) full_area[id] = std::max(full_area[id], v.area());
  }
  if (!has_truth) throw InputError(input + ": no per-pixel instance ids (ground truth) in the frames");
  return full_area;
}

// The estimated floor against the truth plane.
void count_ground(const perception::PerceptionStage& stage, const Eigen::Vector4f& truth_plane, TrackTally& c) {
  if (!stage.ground().found()) return;
  ++c.ground_frames;
  if (truth_plane.head<3>().norm() > 0.5f) {
    const auto& p = stage.ground().plane();
    c.ground_height_err.push_back(std::abs(p.d - truth_plane[3]));
    c.ground_angle_err.push_back(
        std::acos(std::clamp(p.normal.dot(truth_plane.head<3>().normalized()), -1.0f, 1.0f)) * 180.0 / M_PI);
  }
}

// Who is visible this frame, and where the truth people stand.
void see_truth(const Frame& f, const perception::PerceptionStage& stage, std::vector<std::vector<float>>& scratch,
               std::map<uint16_t, double>& full_area, TrackTally& c, FrameTruth& ft) {
  const auto seen = views(f, scratch);
  for (auto [id, v] : seen) {
    ft.visible[id] = v.area() >= 0.5 * full_area[id];
    c.visible_total += ft.visible[id];
  }
  for (const auto& p : f.truth.people)
    if (!p.joints.empty())
      ft.truth_xy[uint16_t(p.id)] = (stage.ground_frame().camera_to_ground * p.joints[0]).head<2>();
}

// Detection precision and recall.
void count_detections(const std::vector<perception::Detection>& dets, const Frame& f, FrameTruth& ft, TrackTally& c) {
  ft.det_owner.assign(dets.size(), 0);
  for (size_t j = 0; j < dets.size(); ++j) {
    const uint16_t id = ft.det_owner[j] = actiond::tools::truth_owner(dets[j], f);
    if (id == 0) {
      ++c.fp;
    } else if (!ft.visible[id]) {
      ++c.ignored;
    } else if (ft.found[id]++ == 0) {
      ++c.tp;
      if (ft.truth_xy.count(id)) c.det_err.push_back((dets[j].centroid.head<2>() - ft.truth_xy[id]).norm());
    } else {
      ++c.fp;
    }
  }
  for (auto [id, vis] : ft.visible) c.fn += vis && !ft.found.count(id);
}

// Recall with the head in the image, and by action.
void count_people(const Frame& f, const CameraIntrinsics& k, FrameTruth& ft, TrackTally& c) {
  for (const auto& p : f.truth.people) {
    const uint16_t id = uint16_t(p.id);
    if (!ft.visible[id]) continue;
    // Head in view: the head joint (3) projects into the image (a detector that looks for
    // heads cannot find a person whose head is cut off by the image border).
    if (p.joints.size() > 3 && p.joints[3].z() > 0) {
      const Eigen::Vector2f px = k.project(p.joints[3]);
      if (px.x() >= 0 && px.y() >= 0 && px.x() < k.width && px.y() < k.height) {
        ++c.head_visible;
        c.head_found += ft.found.count(id) > 0;
      }
    }
    auto& r = c.by_action[p.action.empty() ? "(none)" : p.action];
    ++r.first;
    r.second += ft.found.count(id) > 0;
  }
}

// CLEAR MOT over the confirmed tracks with a detection this frame (Bernardin and Stiefelhagen
// 2008): a person's correspondence of the last frame is kept while its track still covers the
// person, so a second track on the same person is a false positive, not an id switch; only then
// does another track take the person. Returns person -> index into tracks.
std::map<uint16_t, size_t> cover_people(const std::vector<tracking::Track>& tracks, FrameTruth& ft, TrackTally& c) {
  std::map<uint16_t, size_t> cover;
  for (size_t k = 0; k < tracks.size(); ++k) {
    const auto& tr = tracks[k];
    if (tr.state != tracking::TrackState::Confirmed || tr.detection < 0) continue;
    const uint16_t id = ft.det_owner[size_t(tr.detection)];
    if (id != 0 && !ft.visible[id]) continue;
    ++c.track_frames[tr.id];
    if (id != 0) ++c.co_frames[{id, tr.id}];
    if (id == 0) {
      ++c.mot_fp;
      continue;
    }
    auto [it, fresh] = cover.emplace(id, k);
    if (fresh) continue;
    const auto last = c.last_track.find(id);
    if (last != c.last_track.end() && last->second == tr.id) it->second = k;
    ++c.mot_fp;
  }
  return cover;
}

// --verbose: one id switch, with what became of the old track and how many detections the person
// has now: tells a split (two detections), a merge (the old track on another person's detection)
// and a miss (the old track lost) apart.
void print_id_switch(const FrameTruth& ft, uint16_t id, uint64_t old_id, const tracking::Track& tr, bool swap,
                     const std::vector<tracking::Track>& tracks) {
  const tracking::Track* old = nullptr;
  for (const auto& o : tracks) old = o.id == old_id ? &o : old;
  int own = 0;
  for (uint16_t o : ft.det_owner) own += o == id;
  std::string was = "gone";
  if (old) {
    was = tracking::to_string(old->state);
    if (old->detection >= 0) was += " on person " + std::to_string(ft.det_owner[size_t(old->detection)]);
  }
  std::fprintf(stderr,
               "frame %zu t %.2f: person %u track %llu -> %llu (%s, track born %.2f s ago; "
               "old track %s; %d detections of the person)\n",
               ft.index, ft.since_start, unsigned(id), (unsigned long long)old_id, (unsigned long long)tr.id,
               swap ? "swap" : "new", ft.t - tr.first_seen, was.c_str(), own);
}

// Id switches, position errors and fragmentations of the people the tracks cover.
void count_identities(const std::vector<tracking::Track>& tracks, const std::map<uint16_t, size_t>& cover,
                      const FrameTruth& ft, bool verbose, TrackTally& c) {
  std::map<uint16_t, int> covered;
  for (auto [id, k] : cover) {
    const auto& tr = tracks[k];
    covered[id] = 1;
    ++c.mot_tp;
    auto it = c.last_track.find(id);
    if (it != c.last_track.end() && it->second != tr.id) {
      ++c.idsw;
      // A new track for the person (its old one lost) or a swap with another person's track.
      bool swap = false;
      for (auto [other, tid] : c.last_track) swap |= other != id && tid == tr.id;
      ++(swap ? c.idsw_swap : c.idsw_new);
      if (verbose) print_id_switch(ft, id, it->second, tr, swap, tracks);
    }
    c.last_track[id] = tr.id;
    if (ft.truth_xy.count(id)) c.pos_err.push_back((tr.centroid.head<2>() - ft.truth_xy.at(id)).norm());
  }
  for (auto [id, vis] : ft.visible) {
    if (!vis) continue;
    c.mot_fn += !covered.count(id);
    int& st = c.track_status[id];
    if (covered.count(id)) {
      c.frags += st == 2;
      st = 1;
    } else if (st == 1) {
      st = 2;
    }
  }
}

// IDF1's true positives: the person <-> track id matching that maximises the frames covered.
long identity_matches(const std::map<uint16_t, double>& full_area, const TrackTally& c) {
  std::vector<uint16_t> persons;
  std::vector<uint64_t> track_ids;
  for (auto [id, a] : full_area) persons.push_back(id);
  for (auto [tid, k] : c.track_frames) track_ids.push_back(tid);
  long idtp = 0;
  if (!persons.empty() && !track_ids.empty()) {
    Eigen::MatrixXd cost = Eigen::MatrixXd::Zero(Eigen::Index(persons.size()), Eigen::Index(track_ids.size()));
    for (auto [key, k] : c.co_frames) {
      const auto r = std::lower_bound(persons.begin(), persons.end(), key.first) - persons.begin();
      const auto col = std::lower_bound(track_ids.begin(), track_ids.end(), key.second) - track_ids.begin();
      cost(r, col) = -double(k);
    }
    const std::vector<int> m = tracking::solve_assignment(cost);
    for (size_t r = 0; r < m.size(); ++r)
      if (m[r] >= 0) idtp += long(-cost(Eigen::Index(r), m[r]));
  }
  return idtp;
}

// --verbose: who each track followed (a track mostly on nobody is a false person).
void print_tracks(const TrackTally& c) {
  for (auto [tid, k] : c.track_frames) {
    std::string on;
    long people_frames = 0;
    for (auto [key, n] : c.co_frames)
      if (key.second == tid) on += " person " + std::to_string(key.first) + " " + std::to_string(n), people_frames += n;
    std::fprintf(stderr, "track %llu: %ld frames:%s nobody %ld\n", (unsigned long long)tid, k, on.c_str(),
                 k - people_frames);
  }
}

// The figures of the run, from the counts.
struct TrackFigures {
  std::string input;
  size_t frames = 0, people = 0, tracks = 0;
  double seconds = 0, minutes = 0;
  double precision = NAN, recall = NAN, mota = NAN, idf1 = NAN, idp = NAN, idr = NAN, recall_head = NAN;
};

TrackFigures figures(const std::string& input, size_t n, double seconds, size_t people, long idtp, const TrackTally& c) {
  TrackFigures g{input, n, people, c.track_frames.size(), seconds, std::max(1e-9, seconds / 60.0)};
  long output_frames = 0;
  for (auto [tid, k] : c.track_frames) output_frames += k;
  const long idfp = output_frames - idtp, idfn = c.visible_total - idtp;
  g.idp = idtp + idfp ? double(idtp) / double(idtp + idfp) : NAN;
  g.idr = idtp + idfn ? double(idtp) / double(idtp + idfn) : NAN;
  g.idf1 = 2 * idtp + idfp + idfn ? 2.0 * double(idtp) / double(2 * idtp + idfp + idfn) : NAN;
  g.precision = c.tp + c.fp ? double(c.tp) / double(c.tp + c.fp) : NAN;
  g.recall = c.visible_total ? double(c.tp) / double(c.visible_total) : NAN;
  g.mota = c.visible_total ? 1.0 - double(c.mot_fn + c.mot_fp + c.idsw) / double(c.visible_total) : NAN;
  g.recall_head = c.head_visible ? double(c.head_found) / double(c.head_visible) : NAN;
  return g;
}

void print_figures(const TrackFigures& g, const TrackTally& c) {
  std::printf("%s: %zu frames, %.1f s, %zu people, floor found in %ld frames\n", g.input.c_str(), g.frames, g.seconds,
              g.people, c.ground_frames);
  if (!c.ground_height_err.empty())
    std::printf("ground plane: height error median %.3f m (max %.3f), normal error median %.2f deg (max %.2f)\n",
                percentile(c.ground_height_err, 0.5), percentile(c.ground_height_err, 1.0),
                percentile(c.ground_angle_err, 0.5), percentile(c.ground_angle_err, 1.0));
  std::printf(
      "detection: precision %.4f recall %.4f (tp %ld fp %ld fn %ld; %ld visible person-frames, %ld "
      "detections of barely visible people not counted)\n",
      g.precision, g.recall, c.tp, c.fp, c.fn, c.visible_total, c.ignored);
  std::printf(
      "tracking: MOTA %.4f (misses %ld, false positives %ld, id switches %ld = %.2f per minute: %ld to a new "
      "track, %ld swaps)\n",
      g.mota, c.mot_fn, c.mot_fp, c.idsw, double(c.idsw) / g.minutes, c.idsw_new, c.idsw_swap);
  std::printf("identity: IDF1 %.4f IDP %.4f IDR %.4f, fragmentations %ld, %zu tracks\n", g.idf1, g.idp, g.idr, c.frags,
              g.tracks);
  std::printf(
      "position error (track vs hip centre, floor): median %.3f m, p90 %.3f m; detection centroid median "
      "%.3f m\n",
      percentile(c.pos_err, 0.5), percentile(c.pos_err, 0.9), percentile(c.det_err, 0.5));
  std::printf("recall with the head in the image: %.4f (%ld person-frames)\n", g.recall_head, c.head_visible);
  std::printf("recall by action:");
  for (const auto& [a, r] : c.by_action) std::printf(" %s %.3f (%ld)", a.c_str(), double(r.second) / double(r.first), r.first);
  std::printf("\n");
}

nlohmann::json figures_json(const TrackFigures& g, const TrackTally& c) {
  nlohmann::json actions = nlohmann::json::object();
  for (const auto& [a, r] : c.by_action) actions[a] = {{"visible", r.first}, {"detected", r.second}};
  return {{"input", g.input},
          {"frames", g.frames},
          {"seconds", g.seconds},
          {"people", g.people},
          {"ground_frames", c.ground_frames},
          {"ground_height_error_median_m", percentile(c.ground_height_err, 0.5)},
          {"ground_angle_error_median_deg", percentile(c.ground_angle_err, 0.5)},
          {"precision", g.precision},
          {"recall", g.recall},
          {"tp", c.tp},
          {"fp", c.fp},
          {"fn", c.fn},
          {"visible_person_frames", c.visible_total},
          {"mota", g.mota},
          {"mot_misses", c.mot_fn},
          {"mot_false_positives", c.mot_fp},
          {"id_switches", c.idsw},
          {"id_switches_per_minute", double(c.idsw) / g.minutes},
          {"id_switches_new_track", c.idsw_new},
          {"id_switches_swap", c.idsw_swap},
          {"idf1", g.idf1},
          {"idp", g.idp},
          {"idr", g.idr},
          {"fragmentations", c.frags},
          {"tracks", g.tracks},
          {"position_error_median_m", percentile(c.pos_err, 0.5)},
          {"position_error_p90_m", percentile(c.pos_err, 0.9)},
          {"detection_error_median_m", percentile(c.det_err, 0.5)},
          {"recall_head_in_view", g.recall_head},
          {"recall_by_action", actions}};
}

int eval_track(const TrackEvalArgs& args) {
  app::Config cfg = args.config.empty() ? app::Config{} : app::load_config(args.config);
  log::set_level(cfg.general.log_level);  // debug: the re-identification candidates
  io::RgbdReader reader(args.input);
  const size_t n =
      args.max_frames >= 0 ? std::min(reader.frame_count(), size_t(args.max_frames)) : reader.frame_count();
  if (n == 0) throw InputError(args.input + ": no frames");
  const Eigen::Vector4f truth_plane = truth_plane_of(reader);
  Frame f;
  std::vector<std::vector<float>> scratch;
  std::map<uint16_t, double> full_area = full_areas(reader, n, args.input, f, scratch);

  // Pass 2: detect, track, count.
  perception::PerceptionStage stage(reader.header().intrinsics, cfg.perception);
  tracking::Tracker tracker(cfg.tracking);
  TrackTally c;
  reader.read(0, f);
  const double t0 = f.seconds();
  double t_last = t0;
  for (size_t i = 0; i < n; ++i) {
    reader.read(i, f);
    FrameTruth ft;
    ft.index = i, ft.t = t_last = f.seconds(), ft.since_start = ft.t - t0;
    const auto& dets = stage.process(f, tracker.hints());
    const auto& tracks = tracker.update(dets, ft.t);
    count_ground(stage, truth_plane, c);
    see_truth(f, stage, scratch, full_area, c, ft);
    count_detections(dets, f, ft, c);
    if (args.misses) explain_misses(f, i, ft.since_start, stage, dets, ft.det_owner, ft.visible, ft.found);
    count_people(f, reader.header().intrinsics, ft, c);
    count_identities(tracks, cover_people(tracks, ft, c), ft, args.verbose, c);
  }
  const long idtp = identity_matches(full_area, c);
  if (args.verbose) print_tracks(c);
  const TrackFigures g = figures(args.input, n, t_last - t0, full_area.size(), idtp, c);
  print_figures(g, c);
  if (!args.json_out.empty()) std::ofstream(args.json_out) << figures_json(g, c).dump(2) << "\n";
  return 0;
}

actiond::tools::Register reg("track", "people detection and tracking against the ground truth of a synthetic recording",
                             actiond::tools::options_then(add_track_eval_options, eval_track));

}  // namespace
