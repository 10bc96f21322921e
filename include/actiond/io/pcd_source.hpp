#pragma once
// FILE.pcd or DIR (every *.pcd in it, sorted by name) as a FrameSource of depth + colour frames.
// Organised clouds (HEIGHT > 1) become a depth image of the cloud's size (1 mm units) and, when the
// file has rgb/rgba, the colour image; the intrinsics are estimated from the first organised cloud
// by least squares over its valid points (u = fx x/z + cx per column, v = fy y/z + cy per row), so a
// Kinect cloud gives back its camera (pcd-desk: fx = fy = 525, cx = 320, cy = 240 exactly, PCL's
// grabber convention; the data README says 319.5 / 239.5). Clouds
// that do not lie on a pinhole grid (fit residual above max_fit_rms_px) and unorganised clouds are
// projected through `unorganised_intrinsics` (default: Kinect nominal 640x480, 525, 319.5, 239.5)
// with the nearest point winning a pixel.
// Time: PCL's grabbers name files frame_YYYYMMDDTHHMMSS.ffffff.pcd; when every file is named so, a
// frame's time is its name's time minus the first one's (pcd-desk: 0, 0.254, 0.518 s). Otherwise
// frame index / fps.
#include "actiond/io/frame_source.hpp"
#include "actiond/io/pcd_reader.hpp"
#include "actiond/io/playback_pacer.hpp"
#include "actiond/io/source_uri.hpp"

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace actiond::io {

struct PcdSourceParams {
  double fps = 30.0;             // frame rate when the file names carry no times
  bool times_from_names = true;  // use PCL grabber file-name times when every file has one
  CameraIntrinsics unorganised_intrinsics{};  // camera that unorganised clouds are projected into
  double max_fit_rms_px = 0.5;   // an organised cloud fitting worse is treated as unorganised

  // From URI options `fps`, `times_from_names` (0/1), `max_fit_rms_px`.
  static PcdSourceParams from_uri(const std::map<std::string, std::string>& options);
};

// Least-squares pinhole fit of an organised cloud (see above); nullopt when fewer than 100 valid
// points or no spread in x/z or y/z. `rms_px` is the residual over both axes.
struct PinholeFit {
  CameraIntrinsics intrinsics;
  double rms_px = 0;
  size_t points = 0;
};
std::optional<PinholeFit> fit_pinhole(const PointCloud& organised);

// Parses PCL's grabber file name "frame_20121214T142255.814212.pcd" (any prefix before the date)
// into nanoseconds since the Unix epoch, the time taken as UTC; nullopt for other names.
std::optional<int64_t> pcd_name_time_ns(const std::string& filename);

class PcdSource : public FrameSource {
 public:
  // Lists the files and reads the first to fix the camera; throws InputError naming the path.
  PcdSource(const std::string& path_or_dir, const SourceOptions& options, const PcdSourceParams& params = {});

  ReadStatus next(Frame& out) override;
  CameraIntrinsics intrinsics() const override { return intrinsics_; }
  double nominal_fps() const override;
  bool is_live() const override { return false; }
  std::string describe() const override;
  long frame_count() const override { return long(files_.size()); }
  void interrupt() override { pacer_.interrupt(); }

  void seek(size_t i);
  // True when frames are the organised clouds' own pixel grid (false: projected).
  bool organised_grid() const { return grid_; }
  double fit_rms_px() const { return fit_rms_px_; }

 private:
  void to_frame(const PointCloud& cloud, bool has_color, const std::string& file, Frame& out);

  std::string path_;
  SourceOptions options_;
  PcdSourceParams params_;
  std::vector<std::string> files_;
  std::vector<int64_t> times_ns_;
  CameraIntrinsics intrinsics_;
  bool grid_ = false;
  double fit_rms_px_ = -1;
  size_t pos_ = 0;
  uint64_t delivered_ = 0;
  int64_t loop_offset_ns_ = 0;
  PcdReader reader_;
  PointCloud cloud_;
  std::vector<float> zbuffer_;
  PlaybackPacer pacer_;
};

}  // namespace actiond::io
