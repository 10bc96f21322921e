#pragma once
// `tum:DIR`: a TUM RGB-D benchmark folder (Sturm et al., IROS 2012): rgb.txt and depth.txt list
// "timestamp filename" per line (# starts a comment), rgb/ holds 8-bit colour PNGs and depth/ 16-bit
// depth PNGs (value / 5000 = metres, 0 = invalid), registered to colour.
// Association follows TUM's associate.py: every (rgb, depth) pair closer than max_difference_s is a
// candidate, the closest pairs are taken first and each image is used once; frames are then in
// depth-time order and carry the depth timestamp. Without rgb.txt the frames are depth only.
// Intrinsics: the first of camera_primesense.json, camera.json, intrinsics.json,
// camera_intrinsics.json (Open3D format) in DIR; else, when the folder name says freiburg1/2/3,
// TUM's calibrated fx fy cx cy for that camera (distortion ignored; fr3 images are undistorted);
// else the ROS default TUM recommends for registered depth: 525, 525, 319.5, 239.5.
#include "actiond/io/frame_source.hpp"
#include "actiond/io/playback_pacer.hpp"
#include "actiond/io/source_uri.hpp"

#include <map>
#include <string>
#include <vector>

namespace actiond::io {

struct TumParams {
  double max_difference_s = 0.02;  // associate.py's default
  float depth_unit_m = 0.0002f;    // 1 / 5000 m per depth unit

  // From URI options `max_difference_s`, `depth_unit_m`.
  static TumParams from_uri(const std::map<std::string, std::string>& options);
};

struct TumEntry {
  double t = 0;
  std::string file;  // as listed, relative to the folder
};
// Reads a TUM list file; throws InputError naming the file and the line of a malformed entry.
std::vector<TumEntry> read_tum_list(const std::string& path);
// associate.py: index pairs (into rgb, into depth), sorted by depth time.
std::vector<std::pair<size_t, size_t>> associate_tum(const std::vector<TumEntry>& rgb,
                                                     const std::vector<TumEntry>& depth, double max_difference_s);

class TumSource : public FrameSource {
 public:
  // Reads the lists, associates them and reads the first depth image for the size; throws
  // InputError naming the folder or file.
  TumSource(const std::string& dir, const SourceOptions& options, const TumParams& params = {});

  ReadStatus next(Frame& out) override;
  CameraIntrinsics intrinsics() const override { return intrinsics_; }
  double nominal_fps() const override;
  bool is_live() const override { return false; }
  std::string describe() const override;
  long frame_count() const override { return long(frames_.size()); }
  void interrupt() override { pacer_.interrupt(); }

  void seek(size_t i);
  bool has_color() const { return has_color_; }
  std::string intrinsics_source() const { return intrinsics_source_; }

 private:
  struct Item {
    double t = 0;
    std::string depth, color;  // full paths; color "" when depth only
  };
  std::string dir_;
  SourceOptions options_;
  TumParams params_;
  std::vector<Item> frames_;
  CameraIntrinsics intrinsics_;
  std::string intrinsics_source_;
  bool has_color_ = false;
  size_t pos_ = 0;
  uint64_t delivered_ = 0;
  int64_t loop_offset_ns_ = 0;
  PlaybackPacer pacer_;
};

}  // namespace actiond::io
