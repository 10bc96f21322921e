#include "actiond/app/clip_runner.hpp"

#include "actiond/app/open_input.hpp"
#include "actiond/app/pipeline.hpp"
#include "actiond/core/error.hpp"

namespace actiond::app {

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
  for (size_t index = 0;; ++index) {
    io::ReadStatus st = source->next(frame);
    if (st == io::ReadStatus::End) break;
    if (st == io::ReadStatus::Error) throw InputError(source->error());
    if (st != io::ReadStatus::Frame) continue;
    pipeline.process(frame);
    out.index = index;
    out.t = pipeline.stream_time();
    out.truth = &frame.truth;
    out.people.clear();
    for (const auto& p : pipeline.people())
      out.people.push_back({p.track, p.position, p.box, pipeline.flow_of(p.track)});
    on_frame(out);
  }
}

}  // namespace actiond::app
