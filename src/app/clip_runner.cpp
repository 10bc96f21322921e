#include "actiond/app/clip_runner.hpp"

#include "actiond/app/open_input.hpp"
#include "actiond/app/pipeline.hpp"
#include "actiond/core/error.hpp"

#include <algorithm>
#include <map>

namespace actiond::app {
namespace {

// The instance id most of `pixels` carry in `instance` (0 counts as no person).
void majority_id(const std::vector<uint32_t>& pixels, const std::vector<uint16_t>& instance, ClipPerson& p) {
  std::map<uint16_t, int> votes;
  for (uint32_t i : pixels)
    if (i < instance.size()) ++votes[instance[i]];
  int best = 0;
  for (auto [id, n] : votes)
    if (id != 0 && n > best) best = n, p.truth = id;
  p.truth_share = pixels.empty() ? 0.f : float(best) / float(pixels.size());
}

}  // namespace

void run_clip(const std::string& uri, const Config& config, const ClipOptions& options,
              const std::function<void(const ClipFrame&)>& on_frame) {
  io::SourceOptions so = config.source;
  so.paced = false, so.loop = false;
  auto source = open_input(uri, so);
  if (source->is_live()) throw InputError("run_clip: '" + uri + "' is a live source, not a recorded clip");

  // The daemon's own pipeline, with recognition off: the tools classify what it sees.
  Config c = config;
  c.recognition.enabled = false;
  PipelineOptions po;
  po.use_masks = options.use_masks;
  Pipeline pipeline(c, source->intrinsics(), nullptr, 0.0, po);

  Frame frame;
  ClipFrame out;
  std::vector<uint32_t> pixels;
  for (size_t index = 0;; ++index) {
    io::ReadStatus st = source->next(frame);
    if (st == io::ReadStatus::End) break;
    if (st == io::ReadStatus::Error) throw InputError(source->error());
    if (st != io::ReadStatus::Frame) continue;
    pipeline.process(frame);
    out.index = index;
    out.t = pipeline.stream_time();
    out.truth = &frame.truth;
    out.depth = &frame.depth;
    out.people.clear();
    for (const auto& p : pipeline.people()) {
      ClipPerson cp{p.track, p.position, p.box, pipeline.flow_of(p.track)};
      if (options.use_masks) {
        cp.truth = p.track, cp.truth_share = 1.f;
      } else if (!frame.truth.instance.empty()) {
        pixels.clear();
        pipeline.detection_pixels(p.track, pixels);
        majority_id(pixels, frame.truth.instance, cp);
      }
      out.people.push_back(cp);
    }
    on_frame(out);
  }
}

recognition::ClipFeatureCollector collect_scene(const std::string& uri, const Config& config, const ClipOptions& options,
                                                const std::vector<std::string>& classes,
                                                const std::vector<recognition::DescriptorParams>& variants) {
  recognition::ClipFeatureCollector collector(variants);
  run_clip(uri, config, options, [&](const ClipFrame& f) {
    for (const auto& p : f.people) {
      int label = -1;
      if (f.truth && p.truth && p.truth_share >= 0.5f)
        for (const auto& pt : f.truth->people)
          if (pt.id == p.truth) {
            auto it = std::find(classes.begin(), classes.end(), pt.action);
            if (it != classes.end()) label = int(it - classes.begin());
          }
      collector.add(p.track, p.flow, label);
    }
  });
  return collector;
}

std::vector<recognition::LabelledClip> scene_clips(const recognition::ClipFeatureCollector& c, size_t variant,
                                                   int min_frames) {
  std::vector<recognition::LabelledClip> out;
  for (const auto& [id, t] : c.tracks()) {
    if (int(t.frames[variant].size()) < min_frames) continue;
    recognition::LabelledClip lc;
    lc.actor = "scene";
    lc.frames = t.frames[variant];
    lc.frame_labels = t.labels[variant];
    out.push_back(std::move(lc));
  }
  return out;
}

}  // namespace actiond::app
