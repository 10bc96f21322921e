#pragma once
// OpenNI2 frames: a live camera (Kinect, Xtion, any OpenNI2 driver), OpenNI2's synthetic Dummy
// device, or an .oni recording played back through OpenNI2's file driver.
//   openni://          first device         openni://SERIAL   a device by serial (or OpenNI URI)
//   openni://Dummy     OpenNI2's synthetic device (320x240 depth + RGB at 30 fps, no hardware)
//   FILE.oni           playback; as fast as the consumer reads, or at the recorded rate (paced)
// Output: depth uint16 with the unit of the pixel format (1 mm or 100 um), colour RGB8 registered to
// depth (hardware DEPTH_TO_COLOR registration where the device supports it), timestamps in ns.
// next() waits at most about one frame period; interrupt() makes it return at once.
// Reconnecting after an unplug or a stall is the job of ReconnectingSource (reconnecting_source.hpp):
// this source reports the loss (ReadStatus::Error, error()) and stays failed.
#include "actiond/io/frame_source.hpp"
#include "actiond/io/source_uri.hpp"

#include <memory>
#include <string>

namespace actiond::io {

class OpenNiSource : public FrameSource {
 public:
  // `uri.scheme` is "openni" (target "", "Dummy", a serial or an OpenNI device URI) or "oni"
  // (target = path). Throws InputError naming the URI and OpenNI2's extended error when the
  // device or file cannot be opened or has neither a depth nor a colour stream.
  OpenNiSource(const SourceUri& uri, const SourceOptions& options);
  ~OpenNiSource() override;
  OpenNiSource(const OpenNiSource&) = delete;
  OpenNiSource& operator=(const OpenNiSource&) = delete;

  ReadStatus next(Frame& out) override;
  CameraIntrinsics intrinsics() const override;
  double nominal_fps() const override;
  bool is_live() const override;
  std::string describe() const override;
  long frame_count() const override;  // playback: frames it delivers (depth/colour pairs; -1 unknown)
  void interrupt() override;

  bool is_playback() const;
  bool has_depth() const;
  bool has_color() const;
  bool registered() const;            // colour is registered to depth by the device
  std::string depth_mode() const;     // "320x240@30 DEPTH_1_MM", or "" without depth
  std::string color_mode() const;     // "320x240@30 RGB888", or ""
  long dropped_unpaired() const;      // depth or colour frames replaced before their partner came

  struct Impl;  // OpenNI2 objects (src/io/openni_device.hpp); used by OniRecorder
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

// Devices OpenNI2 lists now (URI, name, vendor), one per line; "" when none. Dummy is never listed:
// its driver only answers to the URI "Dummy".
std::string list_openni_devices();

}  // namespace actiond::io
