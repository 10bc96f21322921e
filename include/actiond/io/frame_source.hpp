#pragma once
// Where frames come from: a camera, a recording, a synthetic scene. One interface for all, picked
// by a URI (see source_uri.hpp).
#include "actiond/core/camera_intrinsics.hpp"
#include "actiond/core/frame.hpp"

#include <string>

namespace actiond::io {

enum class ReadStatus {
  Frame,    // `out` holds the next frame
  End,      // a file source reached its end (a live source never ends)
  Timeout,  // a live source had nothing within its timeout; call again
  Error,    // see error(); a live source may recover on the next call (reconnect)
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;

  // Reads the next frame into `out`, reusing its buffers. Blocks at most about one frame period
  // for live sources, so that shutdown is never held up.
  virtual ReadStatus next(Frame& out) = 0;
  virtual CameraIntrinsics intrinsics() const = 0;
  virtual double nominal_fps() const = 0;
  virtual bool is_live() const = 0;
  // The last error, naming the file or device and what was wrong.
  virtual std::string error() const { return error_; }
  // A short human description: "rgbd:/path/scene.rgbd (300 frames)".
  virtual std::string describe() const = 0;
  // Frames in a file source, or -1 when unknown or live.
  virtual long frame_count() const { return -1; }
  // Asks a blocking next() to return soon; safe from another thread.
  virtual void interrupt() {}

 protected:
  std::string error_;
};

}  // namespace actiond::io
