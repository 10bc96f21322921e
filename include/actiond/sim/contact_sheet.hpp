#pragma once
// A preview of a recording: a PNG with one column per chosen frame and four rows (depth, colour,
// instance ids, scene-flow magnitude), for looking at synthetic data with one's own eyes.
#include "actiond/core/frame.hpp"
#include "actiond/io/image_file.hpp"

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

// Colour maps used by the previews: depth (0.5-5 m, black = invalid), instance id (0 = black),
// flow speed (0-3 m/s, black = NaN).
void depth_color(float metres, uint8_t rgb[3]);
void instance_color(uint16_t id, uint8_t rgb[3]);
void speed_color(float mps, uint8_t rgb[3]);

}  // namespace actiond::sim
