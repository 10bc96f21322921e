#include "actiond/sim/recording.hpp"

#include "actiond/core/error.hpp"
#include "actiond/io/rgbd_file.hpp"
#include "actiond/sim/contact_sheet.hpp"
#include "actiond/sim/scene_builder.hpp"
#include "actiond/sim/synthetic_camera.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

namespace actiond::sim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json camera_json(const CameraRig& rig) {
  const Eigen::Vector4f g = rig.ground_plane_camera();
  const auto& k = rig.intrinsics;
  return {{"height_m", rig.height},
          {"tilt_deg", rig.tilt * 180.0 / M_PI},
          {"roll_deg", rig.roll * 180.0 / M_PI},
          {"yaw_deg", rig.yaw * 180.0 / M_PI},
          {"ground_plane_camera", {g[0], g[1], g[2], g[3]}},
          {"intrinsics", {{"width", k.width}, {"height", k.height}, {"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy}}}};
}

json joint_names() {
  json j = json::array();
  for (int i = 0; i < kJointCount; ++i) j.push_back(joint_name(i));
  return j;
}

io::RgbdHeader header_for(const CameraIntrinsics& k, double fps, const json& meta) {
  io::RgbdHeader h;
  h.intrinsics = k;
  h.depth_unit_m = 0.001f;
  h.fps = fps;
  h.metadata_json = meta.dump();
  return h;
}

// Reads an existing manifest (to add to it) or starts an empty one.
json load_manifest(const fs::path& p) {
  if (!fs::exists(p)) return json{{"clips", json::array()}};
  std::ifstream in(p);
  json j = json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.contains("clips") || !j["clips"].is_array())
    throw InputError(p.string() + ": not a manifest (expected {\"clips\": [...]})");
  return j;
}

void save_manifest(const fs::path& p, const json& j) {
  std::ofstream out(p);
  out << j.dump(2) << "\n";
  if (!out) throw InputError("cannot write manifest '" + p.string() + "'");
}

void upsert_clip(json& manifest, const json& clip) {
  for (auto& c : manifest["clips"])
    if (c.value("path", "") == clip["path"]) {
      c = clip;
      return;
    }
  manifest["clips"].push_back(clip);
}

void ensure_dir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError("cannot create directory '" + dir.string() + "': " + ec.message());
}

}  // namespace

CameraIntrinsics intrinsics_for_size(const std::string& size) {
  CameraIntrinsics vga;
  if (size == "640x480") return vga;
  if (size == "320x240") return vga.scaled(320, 240);
  throw InputError("size: '" + size + "' is not supported (expected 640x480 or 320x240)");
}

WriteSummary write_dataset(const DatasetOptions& o) {
  if (o.out.empty()) throw InputError("dataset: --out DIR is required");
  if (o.actors < 1 || o.actors > 999) throw InputError("dataset: --actors must be 1..999");
  if (o.reps < 1 || o.reps > 100) throw InputError("dataset: --reps must be 1..100");
  const std::vector<Action> actions = action_set(o.actions);
  const CameraIntrinsics k = o.width == 640 && o.height == 480 ? CameraIntrinsics{}
                                                               : CameraIntrinsics{}.scaled(o.width, o.height);
  const fs::path dir(o.out);
  ensure_dir(dir);
  json manifest = load_manifest(dir / "manifest.json");
  WriteSummary sum;
  Frame frame;
  for (int a = 0; a < o.actors; ++a) {
    const Session session = make_session(o.seed, a, k);
    for (Action act : actions)
      for (int rep = 1; rep <= o.reps; ++rep) {
        const uint64_t clip_seed = mix_seed(o.seed, uint64_t(a), uint64_t(act) + 1, uint64_t(rep));
        Scene scene = make_clip(session, act, clip_seed);
        const std::string name = session.actor.name + "_" + action_label(act) + "_r" + std::to_string(rep);
        json meta = {{"generator", "actiond-synth dataset"},
                     {"format", 1},
                     {"options",
                      {{"actions", o.actions}, {"actors", o.actors}, {"reps", o.reps}, {"size", std::to_string(o.width) + "x" + std::to_string(o.height)}}},
                     {"seed", o.seed},
                     {"clip_seed", clip_seed},
                     {"action", action_label(act)},
                     {"actor", session.actor.name},
                     {"actor_height_m", session.actor.height},
                     {"rep", rep},
                     {"camera", camera_json(scene.camera)},
                     {"sensor", json::parse(o.sensor.to_json())},
                     {"joint_names", joint_names()}};
        SyntheticCamera cam(std::move(scene), o.sensor, clip_seed, o.fps);
        io::RgbdWriter writer((dir / (name + ".rgbd")).string(), header_for(k, o.fps, meta));
        ContactSheet sheet(5, 256, 192);
        PreviewPicker pick(cam.frame_budget(), sheet.columns());
        while (cam.next(frame)) {
          writer.write(frame);
          if (o.preview && pick.want(frame.index)) sheet.add(frame);
        }
        writer.close();
        if (o.preview) sheet.write((dir / (name + ".png")).string());
        upsert_clip(manifest, {{"path", name + ".rgbd"},
                               {"action", action_label(act)},
                               {"actor", session.actor.name},
                               {"rep", rep},
                               {"frames", cam.frames_delivered()}});
        ++sum.clips;
        sum.frames += cam.frames_delivered();
        sum.dropped += cam.frames_dropped();
      }
  }
  save_manifest(dir / "manifest.json", manifest);
  return sum;
}

WriteSummary write_scene(const SceneOptions& o) {
  if (o.out.empty()) throw InputError("scene: --out FILE.rgbd is required");
  if (o.people < 0 || o.people > 64) throw InputError("scene: --people must be 0..64");
  if (!(o.seconds > 0) || o.seconds > 3600) throw InputError("scene: --seconds must be in (0, 3600]");
  const std::vector<Action> actions = action_set(o.actions);
  const CameraIntrinsics k = o.width == 640 && o.height == 480 ? CameraIntrinsics{}
                                                               : CameraIntrinsics{}.scaled(o.width, o.height);
  const fs::path file(o.out);
  const fs::path dir = file.has_parent_path() ? file.parent_path() : fs::path(".");
  ensure_dir(dir);
  if (!(o.falls_per_min >= 0) || o.falls_per_min > 60) throw InputError("scene: --falls must be 0..60 per minute");
  ScenePlanner planner(o.seed, o.people, actions, k, o.in_view, o.falls_per_min);
  planner.plan_until(o.seconds + 1.0);
  Scene scene = planner.scene();
  scene.duration = o.seconds;
  json meta = {{"generator", "actiond-synth scene"},
               {"format", 1},
               {"options", {{"people", o.people}, {"seconds", o.seconds}, {"actions", o.actions},
                            {"size", std::to_string(o.width) + "x" + std::to_string(o.height)}}},
               {"seed", o.seed},
               {"camera", camera_json(scene.camera)},
               {"sensor", json::parse(o.sensor.to_json())},
               {"joint_names", joint_names()}};
  if (o.in_view) meta["options"]["in_view"] = true;
  if (o.falls_per_min > 0) meta["options"]["falls_per_min"] = o.falls_per_min;
  json people_meta = json::object();
  for (const Person& p : scene.people) people_meta[std::to_string(p.id)] = {{"actor", p.actor.name}, {"height_m", p.actor.height}};
  meta["people"] = people_meta;
  SyntheticCamera cam(std::move(scene), o.sensor, mix_seed(o.seed, 0xF4A3E), o.fps);
  io::RgbdWriter writer(file.string(), header_for(k, o.fps, meta));
  ContactSheet sheet(6, 256, 192);
  PreviewPicker pick(cam.frame_budget(), sheet.columns());
  // Ground-truth segments: runs of the same label per person, in delivered frame indices.
  std::map<uint16_t, json> segments;
  std::map<uint16_t, std::pair<std::string, uint64_t>> open;
  std::map<uint16_t, json> open_extra;  // falls: direction and start posture; lying: the surface
  Frame frame;
  while (cam.next(frame)) {
    const double t = frame.seconds();
    for (const Person& p : cam.scene().people) {
      const std::string label = p.action_at(t);
      auto it = open.find(p.id);
      if (it != open.end() && it->second.first == label) continue;
      if (it != open.end()) {
        if (!it->second.first.empty()) {
          json seg = {{"action", it->second.first}, {"start_frame", it->second.second}, {"end_frame", frame.index}};
          seg.update(open_extra[p.id]);
          segments[p.id].push_back(seg);
        }
        open.erase(it);
      }
      open[p.id] = {label, frame.index};
      open_extra[p.id] = json::object();
      if (const ActionSegment* s = p.segment_at(t)) {
        const ActionParams& ap = s->params;
        if (ap.action == Action::Falling)
          open_extra[p.id] = {{"fall", {{"direction", fall_direction_name(ap.fall_dir)}, {"from", fall_start_name(ap.fall_from)}}}};
        if (ap.action == Action::Lying || ap.action == Action::LyingDown || ap.action == Action::Rising)
          open_extra[p.id] = {{"surface_m", ap.surface}};
      }
    }
    if (!o.flow_truth) frame.truth.flow.clear();
    writer.write(frame);
    if (o.preview && pick.want(frame.index)) sheet.add(frame);
  }
  writer.close();
  const uint64_t n = cam.frames_delivered();
  for (auto& [id, run] : open)
    if (!run.first.empty()) {
      json seg = {{"action", run.first}, {"start_frame", run.second}, {"end_frame", n}};
      seg.update(open_extra[id]);
      segments[id].push_back(seg);
    }
  json people = json::object();
  for (const Person& p : cam.scene().people) people[std::to_string(p.id)] = segments.count(p.id) ? segments[p.id] : json::array();
  if (o.preview) {
    fs::path png = file;
    png.replace_extension(".png");
    sheet.write(png.string());
  }
  json manifest = load_manifest(dir / "manifest.json");
  upsert_clip(manifest, {{"path", file.filename().string()},
                         {"action", "mixed"},
                         {"actor", "scene"},
                         {"rep", 1},
                         {"frames", n},
                         {"people", people}});
  save_manifest(dir / "manifest.json", manifest);
  return {1, n, cam.frames_dropped()};
}

}  // namespace actiond::sim
