#include "actiond/service/latest_frame.hpp"

#include <utility>

namespace actiond::service {

void LatestFrame::offer(const FramePicture& picture) {
  std::lock_guard lock(mutex_);
  pending_.assign(picture);
  fresh_ = true;
}

LatestFrame::Png LatestFrame::png(double now) {
  if (!have_png_ || now - encoded_at_ >= min_interval_s_) {
    bool fresh;
    {
      std::lock_guard lock(mutex_);
      fresh = fresh_;
      if (fresh) std::swap(pending_, current_);  // swaps buffers: nothing copied or allocated
      fresh_ = false;
    }
    if (fresh && !current_.empty()) {
      png_ = encode_png(render_picture(current_, options_));
      png_frame_ = current_.frame;
      png_time_ = current_.time;
      encoded_at_ = now;
      have_png_ = !png_.empty();
    }
  }
  if (!have_png_) return {};
  return {&png_, png_frame_, png_time_};
}

}  // namespace actiond::service
