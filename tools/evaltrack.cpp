// actiond-evaltrack: people detection and tracking against the ground truth of a synthetic
// recording (actiond-synth scene: per-pixel instance ids, per-person joints in Frame::truth).
//   actiond-evaltrack --input FILE.rgbd [--config FILE.toml] [--frames N] [--json FILE] [--verbose] [--misses]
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
#include "common/cli.hpp"
#include "common/truth.hpp"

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

}  // namespace

int main(int argc, char** argv) {
  TrackEvalArgs args;
  if (auto code = actiond::tools::parse_into("actiond-evaltrack",
                                             "People detection and tracking against the ground truth of a "
                                             "synthetic recording.",
                                             add_track_eval_options, args, argc, argv))
    return *code;
  const std::string &input = args.input, &config = args.config, &json_out = args.json_out;
  const long max_frames = args.max_frames;
  const bool verbose = args.verbose, misses = args.misses;
  try {
    app::Config cfg = config.empty() ? app::Config{} : app::load_config(config);
    log::set_level(cfg.general.log_level);  // debug: the re-identification candidates
    io::RgbdReader reader(input);
    const size_t n =
        max_frames >= 0 ? std::min(reader.frame_count(), size_t(max_frames)) : reader.frame_count();
    if (n == 0) throw InputError(input + ": no frames");
    // The truth plane from the generator's metadata, when present.
    Eigen::Vector4f truth_plane(0, 0, 0, 0);
    try {
      const auto meta = nlohmann::json::parse(reader.header().metadata_json);
      const auto& g = meta.at("camera").at("ground_plane_camera");
      truth_plane = Eigen::Vector4f(g[0], g[1], g[2], g[3]);
    } catch (const std::exception&) {
    }

    // Pass 1: each person's largest visible area (the "full silhouette" proxy).
    Frame f;
    std::vector<std::vector<float>> scratch;
    std::map<uint16_t, double> full_area;
    bool has_truth = false;
    for (size_t i = 0; i < n; ++i) {
      reader.read(i, f);
      has_truth |= !f.truth.instance.empty();
      for (auto [id, v] : views(f, scratch)) full_area[id] = std::max(full_area[id], v.area());
    }
    if (!has_truth) throw InputError(input + ": no per-pixel instance ids (ground truth) in the frames");

    // Pass 2: detect, track, count.
    perception::PerceptionStage stage(reader.header().intrinsics, cfg.perception);
    tracking::Tracker tracker(cfg.tracking);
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
    const double t0 = [&] {
      reader.read(0, f);
      return f.seconds();
    }();
    double t_last = t0;
    for (size_t i = 0; i < n; ++i) {
      reader.read(i, f);
      const double t = f.seconds();
      t_last = t;
      const auto& dets = stage.process(f, tracker.hints());
      const auto& tracks = tracker.update(dets, t);
      if (stage.ground().found()) {
        ++ground_frames;
        if (truth_plane.head<3>().norm() > 0.5f) {
          const auto& p = stage.ground().plane();
          ground_height_err.push_back(std::abs(p.d - truth_plane[3]));
          ground_angle_err.push_back(
              std::acos(std::clamp(p.normal.dot(truth_plane.head<3>().normalized()), -1.0f, 1.0f)) * 180.0 /
              M_PI);
        }
      }
      const auto seen = views(f, scratch);
      std::map<uint16_t, bool> visible;
      for (auto [id, v] : seen) {
        visible[id] = v.area() >= 0.5 * full_area[id];
        visible_total += visible[id];
      }
      std::map<uint16_t, Eigen::Vector2f> truth_xy;
      for (const auto& p : f.truth.people)
        if (!p.joints.empty())
          truth_xy[uint16_t(p.id)] = (stage.ground_frame().camera_to_ground * p.joints[0]).head<2>();

      // Detection precision and recall.
      std::vector<uint16_t> det_owner(dets.size());
      std::map<uint16_t, int> found;
      for (size_t j = 0; j < dets.size(); ++j) {
        const uint16_t id = det_owner[j] = actiond::tools::truth_owner(dets[j], f);
        if (id == 0) {
          ++fp;
        } else if (!visible[id]) {
          ++ignored;
        } else if (found[id]++ == 0) {
          ++tp;
          if (truth_xy.count(id)) det_err.push_back((dets[j].centroid.head<2>() - truth_xy[id]).norm());
        } else {
          ++fp;
        }
      }
      for (auto [id, vis] : visible) fn += vis && !found.count(id);
      if (misses) explain_misses(f, i, t - t0, stage, dets, det_owner, visible, found);
      for (const auto& p : f.truth.people) {
        const uint16_t id = uint16_t(p.id);
        if (!visible[id]) continue;
        // Head in view: the head joint (3) projects into the image (a detector that looks for
        // heads cannot find a person whose head is cut off by the image border).
        if (p.joints.size() > 3 && p.joints[3].z() > 0) {
          const Eigen::Vector2f px = reader.header().intrinsics.project(p.joints[3]);
          if (px.x() >= 0 && px.y() >= 0 && px.x() < reader.header().intrinsics.width &&
              px.y() < reader.header().intrinsics.height) {
            ++head_visible;
            head_found += found.count(id) > 0;
          }
        }
        auto& r = by_action[p.action.empty() ? "(none)" : p.action];
        ++r.first;
        r.second += found.count(id) > 0;
      }

      // CLEAR MOT over the confirmed tracks with a detection this frame (Bernardin and
      // Stiefelhagen 2008): a person's correspondence of the last frame is kept while its track
      // still covers the person, so a second track on the same person is a false positive, not
      // an id switch; only then does another track take the person.
      std::map<uint16_t, size_t> cover;  // person -> index into tracks
      for (size_t k = 0; k < tracks.size(); ++k) {
        const auto& tr = tracks[k];
        if (tr.state != tracking::TrackState::Confirmed || tr.detection < 0) continue;
        const uint16_t id = det_owner[size_t(tr.detection)];
        if (id != 0 && !visible[id]) continue;
        ++track_frames[tr.id];
        if (id != 0) ++co_frames[{id, tr.id}];
        if (id == 0) {
          ++mot_fp;
          continue;
        }
        auto [it, fresh] = cover.emplace(id, k);
        if (fresh) continue;
        const auto last = last_track.find(id);
        if (last != last_track.end() && last->second == tr.id) it->second = k;
        ++mot_fp;
      }
      std::map<uint16_t, int> covered;
      for (auto [id, k] : cover) {
        const auto& tr = tracks[k];
        covered[id] = 1;
        ++mot_tp;
        auto it = last_track.find(id);
        if (it != last_track.end() && it->second != tr.id) {
          ++idsw;
          // A new track for the person (its old one lost) or a swap with another person's track.
          bool swap = false;
          for (auto [other, tid] : last_track) swap |= other != id && tid == tr.id;
          ++(swap ? idsw_swap : idsw_new);
          if (verbose) {
            // What became of the old track, and how many detections the person has now: tells
            // a split (two detections), a merge (the old track on another person's detection)
            // and a miss (the old track lost) apart.
            const tracking::Track* old = nullptr;
            for (const auto& o : tracks) old = o.id == it->second ? &o : old;
            int own = 0;
            for (uint16_t o : det_owner) own += o == id;
            std::string was = "gone";
            if (old) {
              was = tracking::to_string(old->state);
              if (old->detection >= 0)
                was += " on person " + std::to_string(det_owner[size_t(old->detection)]);
            }
            std::fprintf(stderr,
                         "frame %zu t %.2f: person %u track %llu -> %llu (%s, track born %.2f s ago; "
                         "old track %s; %d detections of the person)\n",
                         i, t - t0, unsigned(id), (unsigned long long)it->second, (unsigned long long)tr.id,
                         swap ? "swap" : "new", t - tr.first_seen, was.c_str(), own);
          }
        }
        last_track[id] = tr.id;
        if (truth_xy.count(id)) pos_err.push_back((tr.centroid.head<2>() - truth_xy[id]).norm());
      }
      for (auto [id, vis] : visible) {
        if (!vis) continue;
        mot_fn += !covered.count(id);
        int& st = track_status[id];
        if (covered.count(id)) {
          frags += st == 2;
          st = 1;
        } else if (st == 1) {
          st = 2;
        }
      }
    }
    // IDF1: the person <-> track id matching that maximises the frames covered.
    std::vector<uint16_t> persons;
    std::vector<uint64_t> track_ids;
    for (auto [id, a] : full_area) persons.push_back(id);
    for (auto [tid, k] : track_frames) track_ids.push_back(tid);
    long idtp = 0, output_frames = 0;
    for (auto [tid, k] : track_frames) output_frames += k;
    if (!persons.empty() && !track_ids.empty()) {
      Eigen::MatrixXd cost = Eigen::MatrixXd::Zero(Eigen::Index(persons.size()), Eigen::Index(track_ids.size()));
      for (auto [key, k] : co_frames) {
        const auto r = std::lower_bound(persons.begin(), persons.end(), key.first) - persons.begin();
        const auto c = std::lower_bound(track_ids.begin(), track_ids.end(), key.second) - track_ids.begin();
        cost(r, c) = -double(k);
      }
      const std::vector<int> m = tracking::solve_assignment(cost);
      for (size_t r = 0; r < m.size(); ++r)
        if (m[r] >= 0) idtp += long(-cost(Eigen::Index(r), m[r]));
    }
    const long idfp = output_frames - idtp, idfn = visible_total - idtp;
    if (verbose)  // who each track followed: a track mostly on nobody is a false person
      for (auto [tid, k] : track_frames) {
        std::string on;
        long people_frames = 0;
        for (auto [key, c] : co_frames)
          if (key.second == tid) on += " person " + std::to_string(key.first) + " " + std::to_string(c), people_frames += c;
        std::fprintf(stderr, "track %llu: %ld frames:%s nobody %ld\n", (unsigned long long)tid, k, on.c_str(),
                     k - people_frames);
      }
    const double idp = idtp + idfp ? double(idtp) / double(idtp + idfp) : NAN;
    const double idr = idtp + idfn ? double(idtp) / double(idtp + idfn) : NAN;
    const double idf1 = 2 * idtp + idfp + idfn ? 2.0 * double(idtp) / double(2 * idtp + idfp + idfn) : NAN;
    const double minutes = std::max(1e-9, (t_last - t0) / 60.0);
    const double precision = tp + fp ? double(tp) / double(tp + fp) : NAN;
    const double recall = visible_total ? double(tp) / double(visible_total) : NAN;
    const double mota = visible_total ? 1.0 - double(mot_fn + mot_fp + idsw) / double(visible_total) : NAN;

    std::printf("%s: %zu frames, %.1f s, %zu people, floor found in %ld frames\n", input.c_str(), n,
                (t_last - t0), full_area.size(), ground_frames);
    if (!ground_height_err.empty())
      std::printf(
          "ground plane: height error median %.3f m (max %.3f), normal error median %.2f deg (max %.2f)\n",
          percentile(ground_height_err, 0.5), percentile(ground_height_err, 1.0),
          percentile(ground_angle_err, 0.5), percentile(ground_angle_err, 1.0));
    std::printf(
        "detection: precision %.4f recall %.4f (tp %ld fp %ld fn %ld; %ld visible person-frames, %ld "
        "detections of barely visible people not counted)\n",
        precision, recall, tp, fp, fn, visible_total, ignored);
    std::printf(
        "tracking: MOTA %.4f (misses %ld, false positives %ld, id switches %ld = %.2f per minute: %ld to a new "
        "track, %ld swaps)\n",
        mota, mot_fn, mot_fp, idsw, double(idsw) / minutes, idsw_new, idsw_swap);
    std::printf("identity: IDF1 %.4f IDP %.4f IDR %.4f, fragmentations %ld, %zu tracks\n", idf1, idp, idr, frags,
                track_ids.size());
    std::printf(
        "position error (track vs hip centre, floor): median %.3f m, p90 %.3f m; detection centroid median "
        "%.3f m\n",
        percentile(pos_err, 0.5), percentile(pos_err, 0.9), percentile(det_err, 0.5));
    const double recall_head = head_visible ? double(head_found) / double(head_visible) : NAN;
    std::printf("recall with the head in the image: %.4f (%ld person-frames)\n", recall_head, head_visible);
    std::printf("recall by action:");
    nlohmann::json actions = nlohmann::json::object();
    for (const auto& [a, r] : by_action) {
      std::printf(" %s %.3f (%ld)", a.c_str(), double(r.second) / double(r.first), r.first);
      actions[a] = {{"visible", r.first}, {"detected", r.second}};
    }
    std::printf("\n");
    if (!json_out.empty()) {
      nlohmann::json j = {{"input", input},
                          {"frames", n},
                          {"seconds", t_last - t0},
                          {"people", full_area.size()},
                          {"ground_frames", ground_frames},
                          {"ground_height_error_median_m", percentile(ground_height_err, 0.5)},
                          {"ground_angle_error_median_deg", percentile(ground_angle_err, 0.5)},
                          {"precision", precision},
                          {"recall", recall},
                          {"tp", tp},
                          {"fp", fp},
                          {"fn", fn},
                          {"visible_person_frames", visible_total},
                          {"mota", mota},
                          {"mot_misses", mot_fn},
                          {"mot_false_positives", mot_fp},
                          {"id_switches", idsw},
                          {"id_switches_per_minute", double(idsw) / minutes},
                          {"id_switches_new_track", idsw_new},
                          {"id_switches_swap", idsw_swap},
                          {"idf1", idf1},
                          {"idp", idp},
                          {"idr", idr},
                          {"fragmentations", frags},
                          {"tracks", track_ids.size()},
                          {"position_error_median_m", percentile(pos_err, 0.5)},
                          {"position_error_p90_m", percentile(pos_err, 0.9)},
                          {"detection_error_median_m", percentile(det_err, 0.5)},
                          {"recall_head_in_view", recall_head},
                          {"recall_by_action", actions}};
      std::ofstream(json_out) << j.dump(2) << "\n";
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "actiond-evaltrack: %s\n", e.what());
    return 1;
  }
}
