#pragma once
// The OpenNI2 objects behind an OpenNiSource. Private to the io module (OniRecorder attaches an
// openni::Recorder to these streams).
#include "actiond/core/image.hpp"
#include "actiond/io/openni_source.hpp"
#include "openni_runtime.hpp"

#include <OpenNI.h>

#include <atomic>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

namespace actiond::io {

// Sets `flag` when OpenNI2 reports that the device with `uri` was unplugged (driver thread).
class DisconnectWatch : public openni::OpenNI::DeviceDisconnectedListener {
 public:
  explicit DisconnectWatch(std::string uri) : uri_(std::move(uri)) {}
  void onDeviceDisconnected(const openni::DeviceInfo* info) override {
    if (info && uri_ == info->getUri()) flag = true;
  }
  std::atomic<bool> flag{false};

 private:
  std::string uri_;
};

struct OpenNiSource::Impl {
  OpenNiRuntime runtime;  // first member: OpenNI2 is initialised before and shut down after the rest
  std::string name;       // the URI as the user wrote it
  SourceOptions options;
  openni::Device device;
  openni::VideoStream depth, color;
  bool has_depth = false, has_color = false;
  bool playback = false, dummy = false, registered = false;
  bool depth_started = false, color_started = false;
  std::unique_ptr<DisconnectWatch> watch;
  CameraIntrinsics intrinsics;
  double fps = 30.0;
  std::string depth_mode, color_mode, serial;
  long depth_frames_in_file = -1, color_frames_in_file = -1;
  std::string missing_cropping;  // playback: streams recorded without a cropping property

  // Frame assembly: the latest depth and colour frame, paired when both have arrived.
  DepthImage depth_buf;
  ColorImage color_buf, color_native;
  int64_t depth_ts_ns = 0, color_ts_ns = 0;
  bool depth_pending = false, color_pending = false;
  int last_depth_index = 0, last_color_index = 0;
  long dropped_unpaired = 0;
  // Live with frame sync on: pairs must have equal frame numbers (`mismatches` in a row counts
  // towards giving that up for a device whose numbers never match).
  bool synced = false;
  int depth_index = 0, color_index = 0, mismatches = 0;

  // Playback: frames read but not yet paired, in file order. The player hands out records in the
  // order they were written, which may be two depth frames before the colour partner of the
  // first; pairs are made by recorded frame number (`key`: number, plus the pass when looping).
  struct Queued {
    int64_t key = 0, ts_ns = 0;
    DepthImage depth;
    ColorImage color;
  };
  std::deque<Queued> depth_queue, color_queue;
  int depth_pass = 0, color_pass = 0;
  uint64_t delivered = 0;
  int64_t last_frame_ns = 0;
  bool ended = false, failed = false;
  std::atomic<bool> interrupted{false};

  ~Impl();
};

}  // namespace actiond::io
