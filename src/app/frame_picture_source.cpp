#include "actiond/app/frame_picture_source.hpp"

#include <algorithm>

namespace actiond::app {

void fill_frame_picture(const Frame& frame, const Pipeline& pipeline, double unix_time, service::FramePicture& out,
                        std::vector<uint32_t>& scratch) {
  const DepthImage& d = frame.depth;
  out.frame = frame.index;
  out.time = unix_time;
  out.width = d.width;
  out.height = d.height;
  out.unit_m = d.unit_m;
  out.depth.assign(d.data.begin(), d.data.end());
  if (frame.color.width == d.width && frame.color.height == d.height)
    out.rgb.assign(frame.color.data.begin(), frame.color.data.end());
  else
    out.rgb.clear();
  out.boxes.clear();
  if (d.width <= 0) return;
  const uint32_t w = uint32_t(d.width);
  for (const PersonReport& p : pipeline.people()) {
    scratch.clear();
    pipeline.detection_pixels(p.track, scratch);
    if (scratch.empty()) continue;  // missed in this frame
    service::PictureBox b{p.track, d.width, d.height, -1, -1};
    for (uint32_t i : scratch) {
      const int x = int(i % w), y = int(i / w);
      b.x0 = std::min(b.x0, x), b.y0 = std::min(b.y0, y), b.x1 = std::max(b.x1, x), b.y1 = std::max(b.y1, y);
    }
    out.boxes.push_back(b);
  }
}

std::string event_snapshot_png(const service::FramePicture& picture, uint64_t track) {
  service::PictureOptions o;
  o.max_width = 160;
  o.only_track = int64_t(track);
  std::string png = service::encode_png(service::render_picture(picture, o));
  if (png.size() > kMaxSnapshotBytes) {
    o.with_color = false;  // real colour compresses worse than depth
    png = service::encode_png(service::render_picture(picture, o));
  }
  return png.size() > kMaxSnapshotBytes ? std::string() : png;
}

}  // namespace actiond::app
