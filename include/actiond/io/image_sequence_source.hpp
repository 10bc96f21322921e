#pragma once
// `seq:DIR`: a folder of numbered colour + depth images, one frame per number N (zero-padded, as in
// the Kinect recordings of kinect-person-turning):
//   N.jpg | N.png        colour, RGB8 (optional; registered to depth)
//   N_depth.png          depth, 16-bit, `depth_unit_m` metres per unit (default 1 mm)
//   N_mask.jpg | .png    optional person mask: grey >= 128 is the person. Delivered as ground truth:
//                        Frame::truth.instance (1 = person, 0 = not) and truth.people = {id 1}
//                        (people is empty on a frame whose mask is empty)
//   N_camera.xml         optional OpenCV FileStorage with a 3x3 `intrinsic` matrix
// Intrinsics: the first frame's N_camera.xml, else camera.xml / intrinsics.xml (OpenCV, key
// `intrinsic`), else intrinsics.json / camera.json (Open3D), else the Kinect nominal 525 / 525 /
// 319.5 / 239.5 scaled to the image size. Frames are ordered by N; the numbers are frame counters
// (kinect-person-turning: 0..99), so a frame's time is N / fps unless `number_unit_s` says the
// numbers are times (e.g. 1e-6 for microsecond stamps).
#include "actiond/io/frame_source.hpp"
#include "actiond/io/playback_pacer.hpp"
#include "actiond/io/source_uri.hpp"

#include <map>
#include <string>
#include <vector>

namespace actiond::io {

struct ImageSequenceParams {
  double fps = 30.0;            // frame rate when the numbers are frame counters (unknown for the data set)
  double number_unit_s = 0.0;   // > 0: file numbers are times in this unit (seconds per count)
  float depth_unit_m = 0.001f;  // metres per depth PNG unit
  int mask_threshold = 128;     // mask grey value at or above which a pixel is the person

  // From URI options `fps`, `number_unit_s`, `depth_unit_m`, `mask_threshold` (others are ignored).
  static ImageSequenceParams from_uri(const std::map<std::string, std::string>& options);
};

class ImageSequenceSource : public FrameSource {
 public:
  // Lists the folder and reads the first frame's size and the intrinsics; throws InputError naming
  // the folder or file when there is no frame, a frame lacks a file others have, or a file is bad.
  ImageSequenceSource(const std::string& dir, const SourceOptions& options, const ImageSequenceParams& params = {});

  ReadStatus next(Frame& out) override;
  CameraIntrinsics intrinsics() const override { return intrinsics_; }
  double nominal_fps() const override;
  bool is_live() const override { return false; }
  std::string describe() const override;
  long frame_count() const override { return long(items_.size()); }
  void interrupt() override { pacer_.interrupt(); }

  // Positions the source at frame i (0-based, in order of the file numbers) of the first pass.
  void seek(size_t i);
  bool has_color() const { return has_color_; }
  bool has_masks() const { return has_masks_; }

 private:
  struct Item {
    uint64_t number = 0;
    std::string color, depth, mask;  // paths ("" = absent)
  };
  int64_t timestamp_ns(size_t i) const;
  void read_item(const Item& item, Frame& out);

  std::string dir_;
  SourceOptions options_;
  ImageSequenceParams params_;
  std::vector<Item> items_;
  CameraIntrinsics intrinsics_;
  bool has_color_ = false, has_masks_ = false;
  size_t pos_ = 0;
  uint64_t delivered_ = 0;
  int64_t loop_offset_ns_ = 0;
  PlaybackPacer pacer_;
};

}  // namespace actiond::io
