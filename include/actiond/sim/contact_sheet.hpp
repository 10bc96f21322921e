#pragma once
// A preview of a recording: a PNG with one column per chosen frame and four rows (depth, colour,
// instance ids, scene-flow magnitude), for looking at synthetic data with one's own eyes.
#include "actiond/core/frame.hpp"
#include "actiond/io/image_file.hpp"

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace actiond::sim {

class ContactSheet {
 public:
  // Thumbnails of thumb_width x thumb_height (frames are subsampled to fit).
  ContactSheet(int columns, int thumb_width, int thumb_height);
  // Puts `frame` in the next free column (ignored once full).
  void add(const Frame& frame);
  int filled() const { return filled_; }
  int columns() const { return columns_; }
  const io::Image8& image() const { return img_; }
  void write(const std::string& path) const { io::write_png(path, img_); }

 private:
  int columns_, tw_, th_, filled_ = 0;
  io::Image8 img_;
};

// Frames chosen for a preview: `columns` frames evenly across `budget` frames (the centre of
// each of `columns` equal parts). Feed it every frame index in order; it says which to keep.
struct PreviewPicker {
  std::vector<long> targets;
  size_t next = 0;
  PreviewPicker(long budget, int columns) {
    for (int c = 0; c < columns; ++c) targets.push_back(long(std::lround((c + 0.5) * double(budget) / columns)));
  }
  bool want(uint64_t index) {
    if (next < targets.size() && long(index) >= targets[next]) {
      ++next;
      return true;
    }
    return false;
  }
};

// Colour maps used by the previews: depth (0.5-5 m, black = invalid), instance id (0 = black),
// flow speed (0-3 m/s, black = NaN).
void depth_color(float metres, uint8_t rgb[3]);
void instance_color(uint16_t id, uint8_t rgb[3]);
void speed_color(float mps, uint8_t rgb[3]);

}  // namespace actiond::sim
