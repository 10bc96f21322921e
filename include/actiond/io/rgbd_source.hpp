#pragma once
// A .rgbd recording as a FrameSource: frames in order, then End (or again from the start with
// SourceOptions::loop), as fast as asked or paced at the recorded timestamps (SourceOptions::paced).
// Intrinsics and fps come from the file's header. Like the other file sources, a delivered frame's
// `index` is the source's running number, and with `loop` the timestamps go on increasing across
// restarts (one recording span plus one frame period per pass), so that downstream time never
// runs backwards. A file whose writer died is played to its last complete frame (the recovery note
// is logged once).
#include "actiond/io/frame_source.hpp"
#include "actiond/io/playback_pacer.hpp"
#include "actiond/io/rgbd_file.hpp"
#include "actiond/io/source_uri.hpp"

#include <string>

namespace actiond::io {

class RgbdSource : public FrameSource {
 public:
  // Opens the file (throws InputError as RgbdReader does, and when the file holds no frame).
  RgbdSource(const std::string& path, const SourceOptions& options);

  ReadStatus next(Frame& out) override;
  CameraIntrinsics intrinsics() const override { return reader_.header().intrinsics; }
  double nominal_fps() const override { return reader_.header().fps; }
  bool is_live() const override { return false; }
  std::string describe() const override;
  long frame_count() const override { return long(reader_.frame_count()); }
  void interrupt() override { pacer_.interrupt(); }

  // Positions the source at frame i of the first pass (restarts the pacing clock).
  void seek(size_t i);
  const RgbdReader& reader() const { return reader_; }

 private:
  std::string path_;
  SourceOptions options_;
  RgbdReader reader_;
  size_t pos_ = 0;
  uint64_t delivered_ = 0;
  int64_t loop_offset_ns_ = 0;
  PlaybackPacer pacer_;
};

}  // namespace actiond::io
