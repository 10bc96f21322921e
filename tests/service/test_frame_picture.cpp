// Pictures of frames (the web view's depth view, event snapshots) and the rate-limited cache of
// the newest one.
#include "actiond/service/frame_picture.hpp"
#include "actiond/service/latest_frame.hpp"

#include <doctest/doctest.h>

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-but-set-variable"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-function"
#include <stb_image.h>
#pragma GCC diagnostic pop

using namespace actiond::service;

namespace {
// 64 x 48: the left half 1 m away, the right half 5 m, row 0 without readings; person 7 boxed.
FramePicture test_picture(bool colour) {
  FramePicture f;
  f.frame = 1;
  f.width = 64, f.height = 48;
  f.depth.assign(64 * 48, 0);
  for (int y = 1; y < 48; ++y)
    for (int x = 0; x < 64; ++x) f.depth[size_t(y) * 64 + x] = x < 32 ? 1000 : 5000;
  if (colour) f.rgb.assign(64 * 48 * 3, 200);
  f.boxes = {{7, 10, 20, 30, 40}, {8, 40, 20, 50, 40}};
  return f;
}
const uint8_t* pixel(const Raster& r, int x, int y) { return &r.rgb[(size_t(y) * r.width + x) * 3]; }
}  // namespace

TEST_CASE("render_picture: depth colour-mapped near warm far cool, no reading black, boxes in the person's colour") {
  const Raster r = render_picture(test_picture(false), {});
  REQUIRE(r.width == 64);
  REQUIRE(r.height == 48);
  const uint8_t* none = pixel(r, 5, 0);
  CHECK((none[0] == 0 && none[1] == 0 && none[2] == 0));
  const uint8_t* near = pixel(r, 5, 10);
  const uint8_t* far = pixel(r, 60, 10);
  CHECK(near[0] > near[2]);  // warm
  CHECK(far[2] > far[0]);    // cool
  uint8_t c7[3];
  track_colour(7, c7);
  const uint8_t* edge = pixel(r, 10, 35);  // the left edge of person 7's box
  CHECK((edge[0] == c7[0] && edge[1] == c7[1] && edge[2] == c7[2]));
  // Only one person's box in an event snapshot.
  PictureOptions only;
  only.only_track = 8;
  const Raster s = render_picture(test_picture(false), only);
  CHECK(std::equal(pixel(s, 10, 35), pixel(s, 10, 35) + 3, near));
}

TEST_CASE("render_picture: colour beside depth, scaled down to max_width; PNG round trip") {
  PictureOptions o;
  o.max_width = 32;
  const Raster r = render_picture(test_picture(true), o);
  CHECK(r.width == 64);  // two panels of 32
  CHECK(r.height == 24);
  CHECK(pixel(r, 32 + 2, 5)[1] == 200);  // the colour panel
  const std::string png = encode_png(r);
  REQUIRE(png.size() > 8);
  CHECK(png.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0);
  int w = 0, h = 0, n = 0;
  unsigned char* back = stbi_load_from_memory(reinterpret_cast<const unsigned char*>(png.data()), int(png.size()), &w, &h, &n, 3);
  REQUIRE(back != nullptr);
  CHECK(w == r.width);
  CHECK(h == r.height);
  CHECK(std::equal(r.rgb.begin(), r.rgb.end(), back));
  stbi_image_free(back);
  CHECK(render_picture(FramePicture{}, {}).rgb.empty());
  CHECK(encode_png(Raster{}).empty());
}

TEST_CASE("LatestFrame: nothing before a frame; re-encoded at most once per interval; copies reuse their buffers") {
  LatestFrame latest(0.2);
  CHECK(latest.png(0).bytes == nullptr);
  FramePicture f = test_picture(false);
  latest.offer(f);
  auto a = latest.png(1.0);
  REQUIRE(a.bytes != nullptr);
  CHECK(a.frame == 1);
  f.frame = 2;
  latest.offer(f);
  CHECK(latest.png(1.1).frame == 1);  // too soon: the cached picture
  CHECK(latest.png(1.3).frame == 2);
  // A copy into buffers of the frame's size allocates nothing (the pipeline thread's offer).
  FramePicture copy;
  copy.assign(f);
  const uint16_t* buffer = copy.depth.data();
  f.frame = 3;
  copy.assign(f);
  CHECK(copy.depth.data() == buffer);
  CHECK(copy.frame == 3);
}
