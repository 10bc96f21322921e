#pragma once
// The newest frame picture for GET /api/v1/frame.png. The pipeline thread offers a copy at a
// bounded rate into a preallocated buffer (no allocation once the buffers have the frame's size);
// the loop thread encodes the PNG only when a client asks, at most once per `min_interval_s`,
// and serves the cached bytes in between, so many viewers cost one encode.
#include "actiond/service/frame_picture.hpp"

#include <cstdint>
#include <mutex>
#include <string>

namespace actiond::service {

class LatestFrame {
 public:
  explicit LatestFrame(double min_interval_s = 0.2, PictureOptions options = {})
      : min_interval_s_(min_interval_s), options_(options) {}

  // Any thread (the pipeline's): copies `picture` under a short lock.
  void offer(const FramePicture& picture);

  struct Png {
    const std::string* bytes = nullptr;  // null: no frame yet
    uint64_t frame = 0;
    double time = 0;
  };
  // Loop thread: the PNG of the newest frame offered, re-encoded when a newer frame is there and
  // the last encode is at least min_interval_s old (`now`, monotonic seconds).
  Png png(double now);

 private:
  const double min_interval_s_;
  const PictureOptions options_;
  std::mutex mutex_;
  FramePicture pending_;  // written by offer()
  bool fresh_ = false;    // pending_ is newer than current_
  FramePicture current_;  // loop thread only
  std::string png_;
  uint64_t png_frame_ = 0;
  double png_time_ = 0, encoded_at_ = -1e300;
  bool have_png_ = false;
};

}  // namespace actiond::service
