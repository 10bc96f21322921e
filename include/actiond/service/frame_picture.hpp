#pragma once
// A picture of what the camera sees, for the web view (GET /api/v1/frame.png) and for event
// snapshots: colour-mapped depth (near warm, far cool, no reading black), the colour image beside
// it when the camera has one, and each person's box with their id, in the person's colour (the
// web view's map uses the same colours). Plain structs filled by the app; PNG by stb_image_write.
#include <cstdint>
#include <string>
#include <vector>

namespace actiond::service {

struct PictureBox {
  uint64_t track = 0;
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // depth-image pixels, inclusive
};

// A copy of one frame's images and its people's boxes.
struct FramePicture {
  uint64_t frame = 0;  // the source's frame number
  double time = 0;     // Unix seconds
  int width = 0, height = 0;
  float unit_m = 0.001f;        // metres per depth unit
  std::vector<uint16_t> depth;  // width * height, 0 = no reading
  std::vector<uint8_t> rgb;     // width * height * 3 (registered to depth), or empty
  std::vector<PictureBox> boxes;

  bool empty() const { return depth.empty(); }
  // Copies `other` into this one's buffers: no allocation once they have grown to the frame size
  // (what the pipeline thread needs).
  void assign(const FramePicture& other);
};

struct PictureOptions {
  int max_width = 0;           // each panel scaled down (nearest pixel) to at most this wide; 0 = full size
  float near_m = 0.5f, far_m = 6.0f;  // the colour map's range
  bool with_color = true;      // the colour panel, when the frame has colour
  int64_t only_track = -1;     // >= 0: draw that person's box only (an event's snapshot)
};

struct Raster {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
};

// The picture as RGB pixels (empty for an empty frame).
Raster render_picture(const FramePicture& frame, const PictureOptions& options);
// PNG bytes of a raster ("" for an empty one).
std::string encode_png(const Raster& raster);
// A person's colour, hue = id * 137.508 degrees (the web view's colour() does the same).
void track_colour(uint64_t track, uint8_t rgb[3]);

}  // namespace actiond::service
