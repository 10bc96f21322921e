#include "actiond/io/rgbd_source.hpp"

#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"

#include <algorithm>

namespace actiond::io {

RgbdSource::RgbdSource(const std::string& path, const SourceOptions& options)
    : path_(path), options_(options), reader_(path) {
  if (reader_.frame_count() == 0) throw InputError(path + ": no complete frame in the recording");
  if (!reader_.indexed()) log::get("io")->warn("{}", reader_.recovery_note());
  log::get("io")->info("rgbd {}: {} frames {}x{} at {} fps", path, reader_.frame_count(),
                       reader_.header().intrinsics.width, reader_.header().intrinsics.height,
                       reader_.header().fps);
}

std::string RgbdSource::describe() const {
  return "rgbd:" + path_ + " (" + std::to_string(reader_.frame_count()) + " frames)";
}

void RgbdSource::seek(size_t i) {
  pos_ = std::min(i, reader_.frame_count());
  loop_offset_ns_ = 0;
  pacer_.reset();
}

ReadStatus RgbdSource::next(Frame& out) {
  const size_t n = reader_.frame_count();
  if (pos_ >= n) {
    if (!options_.loop) return ReadStatus::End;
    const int64_t period_ns = int64_t(1e9 / reader_.header().fps);
    loop_offset_ns_ += reader_.timestamp_ns(n - 1) - reader_.timestamp_ns(0) + period_ns;
    pos_ = 0;
  }
  const int64_t t = reader_.timestamp_ns(pos_) + loop_offset_ns_;
  // Waits at most about two frame periods, in an interruptible wait (PlaybackPacer), so that a
  // shutdown is never held up; when the frame is not yet due the caller asks again.
  if (options_.paced && !pacer_.wait_until(t, int64_t(2e9 / reader_.header().fps) + 100'000'000))
    return ReadStatus::Timeout;
  try {
    reader_.read(pos_++, out);  // a corrupt frame is reported once, then skipped
  } catch (const InputError& e) {
    error_ = e.what();
    return ReadStatus::Error;
  }
  out.timestamp_ns = t;
  out.index = delivered_++;
  return ReadStatus::Frame;
}

}  // namespace actiond::io
