#include "actiond/app/pipeline.hpp"

#include "actiond/core/clock.hpp"
#include "actiond/core/headroom.hpp"
#include "actiond/core/log.hpp"
#include "actiond/flow/masked_cloud.hpp"
#include "actiond/flow/scene_flow.hpp"
#include "actiond/perception/perception_stage.hpp"
#include "actiond/recognition/action_recognizer.hpp"
#include "actiond/recognition/person_down.hpp"
#include "actiond/tracking/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>

namespace actiond::app {
namespace {

double seconds_since(int64_t t0) { return (monotonic_ns() - t0) * 1e-9; }

// A person taken from the frame's instance ids (--masks): the truth plays the detector and the
// tracker, so that recognition is measured on its own.
struct MaskPerson {
  uint32_t id = 0;
  PointCloud cloud;  // ground frame, flow resolution
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  Eigen::AlignedBox3f box;
  double first_seen = 0, last_seen = 0;
  Eigen::Vector3f velocity = Eigen::Vector3f::Zero();
  bool reported = false;
};

}  // namespace

struct Pipeline::Impl {
  Config config;
  CameraIntrinsics intrinsics;
  PipelineOptions options;
  double time_base;
  perception::PerceptionStage perception;
  tracking::Tracker tracker;
  flow::SceneFlow flow;
  // The descriptor reads the flow's velocities (recognition::VoxelDescriptor::reads_velocities);
  // when not (depth motion maps, the default), people's clouds go to it without the flow, as
  // flow clouds whose velocities are zero and undefined, one per person of the frame.
  bool need_flow = true;
  std::vector<std::unique_ptr<flow::FlowCloud>> positions;
  size_t positions_used = 0, positions_reserved = kWarmPoints;
  recognition::ActionRecognizer recognizer;
  recognition::PersonDown person_down;
  std::vector<recognition::PersonDownEvent> down_events;
  flow::MaskedCloudBuilder masked;
  PointCloud camera_cloud;
  std::vector<uint8_t> mask;
  std::vector<uint8_t> id_seen;  // by instance id, all zero between frames
  std::vector<uint32_t> ids;     // this frame's instance ids, ascending
  std::map<uint32_t, MaskPerson> mask_people;

  bool have_first = false;
  int64_t first_ns = 0;
  double t = 0;
  std::vector<PersonReport> people;
  std::vector<service::Event> events;
  std::vector<recognition::TrackInput> inputs;
  std::vector<recognition::ActionEvent> action_events;
  // The tracks announced with track_new and not yet lost, by id, with their last position: a few
  // people, so a sorted vector (it keeps its storage as people come and go; a set and a map
  // allocated a node per new track).
  struct Announced {
    uint64_t id = 0;
    Eigen::Vector3f position = Eigen::Vector3f::Zero();
  };
  std::vector<Announced> confirmed;
  uint64_t people_seen = 0;
  StageTimes times;
  StageCounts counts;

  Impl(const Config& c, const CameraIntrinsics& k, std::shared_ptr<const recognition::ActionModel> model,
       double base, PipelineOptions opts)
      : config(c),
        intrinsics(k),
        options(opts),
        time_base(base),
        perception(k, c.perception),
        tracker(c.tracking),
        flow(c.flow),
        need_flow(recognition::VoxelDescriptor::reads_velocities(model ? model->descriptor : c.recognition.descriptor)),
        recognizer(c.recognition, std::move(model)),
        person_down(c.recognition.person_down) {
    for (size_t i = 0; !need_flow && i < 2 * kWarmPeople; ++i) {
      positions.push_back(std::make_unique<flow::FlowCloud>());
      positions.back()->reserve(kWarmPoints);
    }
    // Warm capacity (core/headroom.hpp) for the per-frame lists: people, their inputs, events.
    const size_t n = 2 * kWarmPeople;
    people.reserve(n), inputs.reserve(n), confirmed.reserve(n);
    events.reserve(4 * n), action_events.reserve(4 * n), down_events.reserve(n);
  }

  // Wall time and probe count at the start of a stage; stage_end() writes the stage's share.
  struct StageStart {
    int64_t ns = 0;
    long count = 0;
  };
  long probe() const { return options.probe ? options.probe() : 0; }
  StageStart stage_start() const { return {monotonic_ns(), probe()}; }
  void stage_end(const StageStart& s, double& seconds, long& count) const {
    count = probe() - s.count;
    seconds = seconds_since(s.ns);
  }

  service::Event make_event(service::EventType type, uint64_t track, const Eigen::Vector3f& pos) const {
    service::Event e;
    e.type = type;
    e.track = track;
    e.position = pos;
    e.start_time = time_base + t;
    return e;
  }

  std::vector<Announced>::iterator lower_bound(uint64_t id) {
    return std::lower_bound(confirmed.begin(), confirmed.end(), id,
                            [](const Announced& a, uint64_t v) { return a.id < v; });
  }
  Announced* find_confirmed(uint64_t id) {
    auto it = lower_bound(id);
    return it != confirmed.end() && it->id == id ? &*it : nullptr;
  }

  // returning: a person re-identified under an id announced (and lost) before, not counted again.
  Announced& track_born(uint64_t id, const Eigen::Vector3f& pos, double first_seen, bool returning = false) {
    Announced& a = *confirmed.insert(lower_bound(id), Announced{id, pos});
    people_seen += !returning;
    auto e = make_event(service::EventType::track_new, id, pos);
    e.start_time = time_base + first_seen;
    e.confidence = 1.0;
    events.push_back(e);
    log::get("app")->info("track {} born at ({:.2f}, {:.2f})", id, pos.x(), pos.y());
    return a;
  }
  void track_gone(uint64_t id, double first_seen) {
    const auto it = lower_bound(id);
    if (it == confirmed.end() || it->id != id) return;
    person_down.forget(t, id, down_events);
    publish_down();
    auto e = make_event(service::EventType::track_lost, id, it->position);
    confirmed.erase(it);
    e.start_time = time_base + first_seen;
    e.end_time = time_base + t;
    events.push_back(e);
    log::get("app")->info("track {} lost", id);
  }

  // One person of this frame, whichever way it was found: the recogniser's input and the report.
  void add_person(uint32_t id, const Eigen::Vector3f& centroid, const Eigen::Vector3f& velocity,
                  const Eigen::AlignedBox3f& box, float height, double first_seen, const flow::FlowCloud* f) {
    inputs.push_back({id, centroid, box.sizes(), f});
    PersonReport p;
    p.track = id;
    p.position = centroid;
    p.velocity = velocity;
    p.box = box.sizes();
    p.box_min = box.min();
    p.box_max = box.max();
    p.height = height;
    p.first_seen = time_base + first_seen;
    people.push_back(p);
  }

  // A person's flow cloud for the recogniser: the 3D flow (thesis chapter 5) when the descriptor
  // reads velocities, else the cloud alone.
  const flow::FlowCloud* person_flow(uint32_t id, const PointCloud& cloud, double time) {
    if (need_flow) {
      flow.compute(id, cloud, time);
      return flow.flow(id);
    }
    // As flow::SceneFlow does: every slot is kept at the largest cloud seen, twice over (any person
    // may be the next to have it), so a slot never grows on its own.
    if (cloud.size() > positions_reserved) {
      positions_reserved = 2 * cloud.size();
      for (auto& p : positions) p->reserve(positions_reserved);
    }
    if (positions_used == positions.size()) {
      positions.push_back(std::make_unique<flow::FlowCloud>());
      positions.back()->reserve(positions_reserved);
    }
    flow::FlowCloud& f = *positions[positions_used++];
    f.resize(cloud.size());  // zero velocities, none defined (keeps its storage)
    f.points = cloud;
    return &f;
  }

  // People from the detector and the tracker (the daemon's way).
  void detect_and_track(const Frame& frame) {
    StageStart s = stage_start();
    const auto& detections = perception.process(frame, tracker.hints());
    stage_end(s, times.perception, counts.perception);
    s = stage_start();
    const auto& tracks = tracker.update(detections, t);
    stage_end(s, times.tracking, counts.tracking);

    s = stage_start();
    for (const auto& tr : tracks) {
      if (tr.state == tracking::TrackState::Deleted) {
        track_gone(tr.id, tr.first_seen);
        continue;
      }
      if (tr.state != tracking::TrackState::Confirmed) continue;
      Announced* a = find_confirmed(tr.id);
      if (!a) a = &track_born(tr.id, tr.centroid, tr.first_seen, tr.returned);
      a->position = tr.centroid;
      const flow::FlowCloud* f = nullptr;
      if (tr.detection >= 0 && !tr.cloud.empty()) f = person_flow(uint32_t(tr.id), tr.cloud, tr.cloud_time);
      add_person(uint32_t(tr.id), tr.centroid, Eigen::Vector3f(tr.velocity().x(), tr.velocity().y(), 0.f), tr.box,
                 tr.height, tr.first_seen, f);
    }
    flow.forget_stale(t);
    stage_end(s, times.flow, counts.flow);
  }

  // People from the instance ids (--masks).
  void take_from_masks(const Frame& frame) {
    StageStart s = stage_start();
    perception.process(frame);  // the floor, when one is in view
    const perception::GroundFrame ground =
        perception.ground().found() ? perception.ground_frame() : perception::image_up_frame();
    stage_end(s, times.perception, counts.perception);

    s = stage_start();
    const auto& inst = frame.truth.instance;
    // The frame's instance ids (a std::set here allocated a node per id and frame).
    id_seen.resize(size_t(std::numeric_limits<uint16_t>::max()) + 1);
    ids.clear();
    for (uint16_t v : inst)
      if (v && !id_seen[v]) id_seen[v] = 1, ids.push_back(v);
    std::sort(ids.begin(), ids.end());
    for (uint32_t id : ids) id_seen[id] = 0;
    mask.resize(inst.size());
    for (uint32_t id : ids) {
      for (size_t i = 0; i < inst.size(); ++i) mask[i] = inst[i] == id;
      masked.build(frame.depth, frame.color, intrinsics, mask.data(), float(config.perception.voxel.flow_leaf),
                   camera_cloud);
      if (camera_cloud.size() < 30) continue;  // a sliver at the image edge is no person
      MaskPerson& mp = mask_people[id];
      if (mp.id == 0) mp.id = id, mp.first_seen = t;
      perception::transform_cloud(camera_cloud, ground.camera_to_ground, mp.cloud);
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      mp.box = Eigen::AlignedBox3f();
      for (size_t i = 0; i < mp.cloud.size(); ++i) {
        sum += mp.cloud.point(i);
        mp.box.extend(mp.cloud.point(i));
      }
      Eigen::Vector3f c = sum / float(mp.cloud.size());
      if (t > mp.last_seen && mp.last_seen > 0) mp.velocity = (c - mp.centroid) / float(t - mp.last_seen);
      mp.centroid = c;
      mp.last_seen = t;
    }
    stage_end(s, times.tracking, counts.tracking);

    s = stage_start();
    for (auto it = mask_people.begin(); it != mask_people.end();) {
      MaskPerson& mp = it->second;
      if (t - mp.last_seen > config.flow.forget_after) {  // gone from view
        track_gone(mp.id, mp.first_seen);
        it = mask_people.erase(it);
        continue;
      }
      if (mp.last_seen == t) {
        if (!mp.reported) track_born(mp.id, mp.centroid, mp.first_seen), mp.reported = true;
        if (Announced* a = find_confirmed(mp.id)) a->position = mp.centroid;
        add_person(mp.id, mp.centroid, mp.velocity, mp.box, mp.box.max().z(), mp.first_seen, person_flow(mp.id, mp.cloud, t));
      }
      ++it;
    }
    flow.forget_stale(t);
    stage_end(s, times.flow, counts.flow);
  }

  void publish_actions() {
    for (const auto& a : action_events) {
      auto type = a.type == "action_started" ? service::EventType::action_started : service::EventType::action_ended;
      const Announced* known = find_confirmed(a.track);
      const Eigen::Vector3f pos = known ? known->position : Eigen::Vector3f::Zero();
      service::Event e = make_event(type, a.track, pos);
      e.action = a.action;
      e.confidence = a.confidence;
      e.start_time = time_base + a.start_t;
      if (type == service::EventType::action_ended) e.end_time = time_base + a.t;
      events.push_back(e);
    }
    action_events.clear();
  }

  // person_down / person_up (recognition/person_down.hpp) as service events.
  void publish_down() {
    for (const auto& d : down_events) {
      const Announced* known = find_confirmed(d.track);
      service::Event e = make_event(d.down ? service::EventType::person_down : service::EventType::person_up, d.track,
                                    known ? known->position : Eigen::Vector3f::Zero());
      e.action = "lying";
      e.confidence = d.confidence;
      e.start_time = time_base + d.since;
      if (!d.down) e.end_time = time_base + d.t;
      events.push_back(e);
    }
    down_events.clear();
  }

  void process(const Frame& frame) {
    const StageStart start = stage_start();
    if (!have_first) have_first = true, first_ns = frame.timestamp_ns;
    t = std::max(0.0, (frame.timestamp_ns - first_ns) * 1e-9);
    people.clear();
    events.clear();
    inputs.clear();
    positions_used = 0;
    if (options.use_masks) take_from_masks(frame);
    else detect_and_track(frame);

    const StageStart s = stage_start();
    if (config.recognition.enabled) {
      recognizer.update(t, inputs, action_events);
      publish_actions();
      for (auto& p : people) {
        const recognition::TrackStatus* st = recognizer.status_of(p.track);
        if (!st || st->action.empty()) continue;
        p.action = st->action;
        p.confidence = st->action_confidence;
        p.since = time_base + st->action_start;
      }
      for (const auto& p : people) person_down.update(t, p.track, p.box_max.z(), p.box_min.z(), down_events);
      publish_down();
    }
    stage_end(s, times.recognition, counts.recognition);
    stage_end(start, times.total, counts.total);
  }

  void finish() {
    events.clear();
    people.clear();  // nobody is tracked once the input has ended
    recognizer.finish(t, action_events);
    publish_actions();
    std::vector<uint64_t> open;
    for (const Announced& a : confirmed) open.push_back(a.id);
    for (uint64_t id : open) {
      double first = 0;
      for (auto& tr : tracker.tracks())
        if (tr.id == id) first = tr.first_seen;
      if (auto it = mask_people.find(uint32_t(id)); it != mask_people.end()) first = it->second.first_seen;
      track_gone(id, first);
    }
  }
};

Pipeline::Pipeline(const Config& config, const CameraIntrinsics& intrinsics,
                   std::shared_ptr<const recognition::ActionModel> model, double time_base, PipelineOptions options)
    : impl_(std::make_unique<Impl>(config, intrinsics, std::move(model), time_base, options)) {}
Pipeline::~Pipeline() = default;

void Pipeline::process(const Frame& frame) { impl_->process(frame); }
const std::vector<PersonReport>& Pipeline::people() const { return impl_->people; }
const std::vector<service::Event>& Pipeline::events() const { return impl_->events; }
const StageTimes& Pipeline::times() const { return impl_->times; }
const StageCounts& Pipeline::counts() const { return impl_->counts; }
double Pipeline::stream_time() const { return impl_->t; }
uint64_t Pipeline::people_seen() const { return impl_->people_seen; }
bool Pipeline::ground_found() const { return impl_->perception.ground().found(); }
bool Pipeline::floor_seen(double& camera_height_m, double& tilt_deg) const {
  const auto& g = impl_->perception.ground();
  using Source = perception::GroundPlane::Source;
  if (g.source() != Source::Ransac && g.source() != Source::Refined) return false;
  camera_height_m = g.plane().d;
  tilt_deg = std::asin(std::clamp(-double(g.plane().normal.z()), -1.0, 1.0)) * 57.29577951308232;
  return true;
}
void Pipeline::finish() { impl_->finish(); }
perception::BackgroundModel& Pipeline::background() { return impl_->perception.background(); }
const flow::FlowCloud* Pipeline::flow_of(uint32_t track) const {
  for (const auto& in : impl_->inputs)
    if (in.track == track) return in.flow;  // computed this frame, or null
  return nullptr;
}

void Pipeline::detection_pixels(uint32_t track, std::vector<uint32_t>& out) const {
  // The tracker knows each track's detection of this frame; with masks it has no tracks.
  const auto& tracks = impl_->tracker.tracks();
  const auto it = std::find_if(tracks.begin(), tracks.end(), [&](const tracking::Track& tr) {
    return tr.id == track && tr.state == tracking::TrackState::Confirmed;
  });
  const auto& detections = impl_->perception.detections();
  if (it == tracks.end() || it->detection < 0 || it->detection >= int(detections.size())) return;
  // Detection pixels index the organised cloud, which covers the region of interest at stride 1.
  const auto& roi = impl_->config.perception.cloud;
  const uint32_t cw = impl_->perception.cloud().width, iw = uint32_t(impl_->intrinsics.width);
  for (uint32_t i : detections[size_t(it->detection)].pixels)
    out.push_back((uint32_t(roi.roi_top) + i / cw) * iw + uint32_t(roi.roi_left) + i % cw);
}

}  // namespace actiond::app
