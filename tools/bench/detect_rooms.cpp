// actiond-bench detect-rooms: detection precision and recall per room, with and without the
// learned background (issue #20: furniture, wall corners and shelves taken for people).
//   actiond-bench detect-rooms (--manifest DIR/manifest.json | --scene FILE.rgbd ...) [--json FILE]
// A manifest's clips are grouped by actor (each actor of `actiond-synth dataset` has one room);
// each --scene file is its own room. Every clip runs the perception stage and the tracker from a
// fresh start (a clip has no empty room to learn beforehand), twice: background on and off.
// Counted as actiond-eval track counts detections: a detection belongs to the person whose
// instance id holds >= 50 % of its pixels, else it is a false person; a second detection of one
// person is a false one too. A person is visible in a frame when their pixel count times their
// median depth squared is at least half the largest over the clip; detections of people less
// visible are not counted.
#include "common/subcommands.hpp"
#include "common/truth.hpp"

#include "actiond/core/error.hpp"
#include "actiond/io/rgbd_file.hpp"
#include "actiond/perception/perception_stage.hpp"
#include "actiond/recognition/manifest.hpp"
#include "actiond/tracking/tracker.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace actiond;

struct Counts {
  long tp = 0, fp = 0, fn = 0, frames = 0;
  double precision() const { return tp + fp ? double(tp) / double(tp + fp) : 1.0; }
  double recall() const { return tp + fn ? double(tp) / double(tp + fn) : 1.0; }
  void add(const Counts& o) { tp += o.tp, fp += o.fp, fn += o.fn, frames += o.frames; }
};

// Per instance id: visible pixels times median depth squared (an area that does not depend on the
// distance), as actiond-eval track's visibility proxy.
std::map<uint16_t, double> person_areas(const Frame& f) {
  std::map<uint16_t, std::vector<float>> z;
  if (f.truth.instance.size() != f.depth.data.size()) return {};
  for (size_t i = 0; i < f.truth.instance.size(); ++i)
    if (f.truth.instance[i] && f.depth.data[i]) z[f.truth.instance[i]].push_back(f.depth.data[i] * f.depth.unit_m);
  std::map<uint16_t, double> out;
  for (auto& [id, v] : z) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    const double m = v[v.size() / 2];
    out[id] = double(v.size()) * m * m;
  }
  return out;
}

// Both runs of one clip: [0] background on, [1] off.
std::array<Counts, 2> run_clip(const std::string& path) {
  io::RgbdReader reader(path);
  const size_t n = reader.frame_count();
  Frame f;
  std::map<uint16_t, double> full;
  for (size_t i = 0; i < n; ++i) {
    reader.read(i, f);
    for (auto [id, a] : person_areas(f)) full[id] = std::max(full[id], a);
  }
  std::array<Counts, 2> out;
  for (int run = 0; run < 2; ++run) {
    perception::PerceptionParams pp;
    pp.background.enabled = run == 0;
    perception::PerceptionStage stage(reader.header().intrinsics, pp);
    tracking::Tracker tracker;
    Counts& c = out[size_t(run)];
    for (size_t i = 0; i < n; ++i) {
      reader.read(i, f);
      const auto& dets = stage.process(f, tracker.hints());
      tracker.update(dets, f.seconds());
      std::map<uint16_t, bool> visible;
      for (auto [id, a] : person_areas(f)) visible[id] = a >= 0.5 * full[id];
      std::map<uint16_t, int> found;
      for (const auto& d : dets) {
        const uint16_t id = actiond::tools::truth_owner(d, f);
        if (id == 0) ++c.fp;
        else if (!visible[id]) continue;
        else if (found[id]++ == 0) ++c.tp;
        else ++c.fp;
      }
      for (auto [id, vis] : visible) c.fn += vis && !found.count(id);
      ++c.frames;
    }
  }
  return out;
}

struct RoomsArgs {
  std::string manifest, json_out;
  std::vector<std::string> scenes;
};

int bench_detect_rooms(const RoomsArgs& a) {
  const std::string &manifest = a.manifest, &json_out = a.json_out;
  const std::vector<std::string>& scenes = a.scenes;
  if (manifest.empty() && scenes.empty()) throw InputError("detect-rooms: give --manifest or --scene");
  // Room name -> clips.
  std::map<std::string, std::vector<std::string>> rooms;
  if (!manifest.empty())
    for (const auto& c : recognition::read_manifest(manifest)) rooms[c.actor].push_back(c.path);
  for (const auto& s : scenes) rooms[s].push_back(s);

  std::printf("detection per room, background on | off (fresh start per clip)\n");
  std::printf("%-28s %6s | %9s %7s %8s | %9s %7s %8s\n", "room", "frames", "precision", "recall", "false/fr",
              "precision", "recall", "false/fr");
  nlohmann::json out = {{"command", "detect-rooms"}, {"rooms", nlohmann::json::array()}};
  std::array<Counts, 2> all;
  for (const auto& [room, clips] : rooms) {
    std::array<Counts, 2> r;
    for (const auto& clip : clips) {
      const auto c = run_clip(clip);
      r[0].add(c[0]), r[1].add(c[1]);
    }
    all[0].add(r[0]), all[1].add(r[1]);
    const auto fpf = [](const Counts& c) { return double(c.fp) / double(std::max(1L, c.frames)); };
    std::printf("%-28s %6ld | %9.4f %7.4f %8.3f | %9.4f %7.4f %8.3f\n", room.c_str(), r[0].frames,
                r[0].precision(), r[0].recall(), fpf(r[0]), r[1].precision(), r[1].recall(), fpf(r[1]));
    nlohmann::json j = {{"room", room}, {"clips", clips.size()}, {"frames", r[0].frames}};
    for (int k = 0; k < 2; ++k)
      j[k == 0 ? "background" : "no_background"] = {{"precision", r[size_t(k)].precision()},
                                                     {"recall", r[size_t(k)].recall()},
                                                     {"tp", r[size_t(k)].tp},
                                                     {"fp", r[size_t(k)].fp},
                                                     {"fn", r[size_t(k)].fn}};
    out["rooms"].push_back(j);
  }
  std::printf("%-28s %6ld | %9.4f %7.4f %8.3f | %9.4f %7.4f %8.3f\n", "all", all[0].frames, all[0].precision(),
              all[0].recall(), double(all[0].fp) / double(std::max(1L, all[0].frames)), all[1].precision(),
              all[1].recall(), double(all[1].fp) / double(std::max(1L, all[1].frames)));
  if (!json_out.empty()) std::ofstream(json_out) << out.dump(2) << "\n";
  return 0;
}

void add_detect_rooms_options(CLI::App& sub, RoomsArgs& a) {
  sub.add_option("--manifest", a.manifest, "DIR/manifest.json: clips grouped by actor, one room each");
  sub.add_option("--scene", a.scenes, "FILE.rgbd: a room of its own (repeatable)");
  sub.add_option("--json", a.json_out, "also write the figures as JSON");
}

actiond::tools::Register reg("detect-rooms",
                             "detection precision per room, with and without the learned background",
                             actiond::tools::options_then(add_detect_rooms_options, bench_detect_rooms));

}  // namespace
