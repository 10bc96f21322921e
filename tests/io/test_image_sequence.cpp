#include "actiond/core/error.hpp"
#include "actiond/io/image_file.hpp"
#include "actiond/io/image_sequence_source.hpp"
#include "actiond/io/intrinsics_file.hpp"
#include "test_support.hpp"

#include <algorithm>
#include <fstream>
#include <thread>

using namespace actiond;
namespace fs = std::filesystem;

namespace {


// A tiny sequence: frames 3, 5 and 10 of 4x2 pixels, depth 1000 + 100 * number + pixel, colour and
// masks (the left half is the person).
fs::path make_sequence(const std::string& name) {
  auto dir = test::scratch_dir(name);
  for (int n : {10, 3, 5}) {
    char stem[16];
    std::snprintf(stem, sizeof stem, "%06d", n);
    io::Image16 d{4, 2, {}};
    io::Image8 c{4, 2, 3, {}}, m{4, 2, 1, {}};
    for (int i = 0; i < 8; ++i) {
      d.data.push_back(uint16_t(1000 + 100 * n + i));
      for (int k = 0; k < 3; ++k) c.data.push_back(uint8_t(10 * n + k));
      m.data.push_back(i % 4 < 2 ? 250 : 20);
    }
    io::write_png16((dir / (std::string(stem) + "_depth.png")).string(), d);
    io::write_png((dir / (std::string(stem) + ".png")).string(), c);
    io::write_png((dir / (std::string(stem) + "_mask.png")).string(), m);
  }
  return dir;
}

std::string error_of(const fs::path& dir) {
  try {
    io::ImageSequenceSource s(dir.string(), {});
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("image sequence kinect-person-turning: 100 frames with person masks") {
  ACTIOND_REQUIRE_DATA("kinect-person-turning");
  io::ImageSequenceSource src(test::shared_data("kinect-person-turning").string(), {});
  CHECK(src.frame_count() == 100);
  CHECK(src.has_color());
  CHECK(src.has_masks());
  const CameraIntrinsics k = src.intrinsics();  // from 0000000000_camera.xml
  CHECK(k.width == 640);
  CHECK(k.height == 480);
  CHECK(k.fx == 525.0);
  CHECK(k.fy == 525.0);
  CHECK(k.cx == 320.0);
  CHECK(k.cy == 240.0);
  Frame f;
  int frames = 0;
  double min_cover = 1, max_cover = 0;
  float zlo_min = 1e9f, zhi_max = 0;
  // Every 11th frame (0, 11, ..., 99), so that the test stays fast under sanitizers.
  for (size_t n = 0; n < 100; n += 11) {
    src.seek(n);
    REQUIRE(src.next(f) == io::ReadStatus::Frame);
    CAPTURE(n);
    REQUIRE(f.depth.width == 640);
    REQUIRE(f.depth.height == 480);
    REQUIRE(f.color.width == 640);
    CHECK(f.depth.unit_m == 0.001f);
    CHECK(f.index == uint64_t(frames));  // a running count of delivered frames
    CHECK(f.timestamp_ns == int64_t(std::llround(n * 1e9 / 30)));  // file numbers are frame counters
    REQUIRE(f.truth.instance.size() == 640u * 480u);
    REQUIRE(f.truth.people.size() == 1);
    CHECK(f.truth.people[0].id == 1);
    // Depth of the masked person: a robust range (2nd..98th percentile; the JPEG mask edge catches some
    // wall and shadow pixels).
    std::vector<float> z;
    size_t person = 0;
    for (size_t i = 0; i < f.truth.instance.size(); ++i) {
      if (!f.truth.instance[i]) continue;
      ++person;
      if (f.depth.data[i]) z.push_back(f.depth.data[i] * f.depth.unit_m);
    }
    REQUIRE(z.size() > 1000);
    std::sort(z.begin(), z.end());
    const float lo = z[z.size() / 50], hi = z[z.size() * 49 / 50];
    zlo_min = std::min(zlo_min, lo), zhi_max = std::max(zhi_max, hi);
    const double cover = double(person) / f.truth.instance.size();
    min_cover = std::min(min_cover, cover), max_cover = std::max(max_cover, cover);
    // Most masked pixels have depth (the projector shadow lies beside the person, not on them).
    CHECK(double(z.size()) / person > 0.9);
    ++frames;
  }
  CHECK(frames == 10);
  src.seek(99);
  CHECK(src.next(f) == io::ReadStatus::Frame);
  CHECK(src.next(f) == io::ReadStatus::End);
  MESSAGE("person depth 2-98 % over 10 frames: " << zlo_min << " .. " << zhi_max << " m; mask cover "
                                                   << min_cover << " .. " << max_cover);
  CHECK(zlo_min > 0.6f);
  CHECK(zhi_max < 1.15f);  // measured 0.69 .. 1.04 m
  CHECK(min_cover > 0.09);  // measured 12 .. 22 % of the image
  CHECK(max_cover < 0.28);
}

TEST_CASE("image sequence: order by number, timestamps, masks, intrinsics, loop") {
  auto dir = make_sequence("seq-small");
  test::write_text(dir / "intrinsics.json", R"({"width": 4, "height": 2, "intrinsic_matrix": [3, 0, 0, 0, 4, 0, 1.5, 0.5, 1]})");
  io::ImageSequenceParams p;
  p.fps = 10;
  io::SourceOptions o;
  o.loop = true;
  io::ImageSequenceSource src(dir.string(), o, p);
  CHECK(src.frame_count() == 3);
  CHECK(src.intrinsics() == CameraIntrinsics{4, 2, 3, 4, 1.5, 0.5});
  Frame f;
  const int numbers[] = {3, 5, 10, 3};
  const int64_t times[] = {300000000, 500000000, 1000000000, 1100000000};
  for (int i = 0; i < 4; ++i) {
    CAPTURE(i);
    REQUIRE(src.next(f) == io::ReadStatus::Frame);
    CHECK(f.index == uint64_t(i));
    CHECK(f.timestamp_ns == times[i]);  // looping continues the clock: + span 0.7 s + one period 0.1 s
    CHECK(f.depth.at(1, 3) == 1000 + 100 * numbers[i] + 7);
    CHECK(int(f.color.at(0, 0)[1]) == 10 * numbers[i] + 1);
    CHECK(f.truth.instance == std::vector<uint16_t>{1, 1, 0, 0, 1, 1, 0, 0});
    CHECK(f.truth.people.size() == 1);
  }

  // Numbers as times (microseconds), and the OpenCV intrinsics file wins over the JSON one.
  test::write_text(dir / "000003_camera.xml",
             "<?xml version=\"1.0\"?>\n<opencv_storage>\n<intrinsic type_id=\"opencv-matrix\">\n<rows>3</rows>\n"
             "<cols>3</cols>\n<dt>f</dt>\n<data>\n 2. 0. 1.5 0. 2. 0.5 0. 0. 1.</data></intrinsic>\n"
             "</opencv_storage>\n");
  p.number_unit_s = 1e-6;
  io::ImageSequenceSource us(dir.string(), {}, p);
  CHECK(us.intrinsics().fx == 2.0);
  REQUIRE(us.next(f) == io::ReadStatus::Frame);
  CHECK(f.timestamp_ns == 3000);
  CHECK(us.nominal_fps() == doctest::Approx(2.0 / 7e-6));
  REQUIRE(us.next(f) == io::ReadStatus::Frame);
  REQUIRE(us.next(f) == io::ReadStatus::Frame);
  CHECK(us.next(f) == io::ReadStatus::End);

  // URI options
  auto q = io::ImageSequenceParams::from_uri({{"fps", "15"}, {"mask_threshold", "200"}});
  CHECK(q.fps == 15.0);
  CHECK(q.mask_threshold == 200);
  CHECK_THROWS_WITH_AS(io::ImageSequenceParams::from_uri({{"fps", "fast"}}), doctest::Contains("fps='fast'"),
                       InputError);
}

TEST_CASE("image sequence: a paced source returns soon when interrupted") {
  auto dir = make_sequence("seq-paced");
  io::ImageSequenceParams p;
  p.fps = 0.5;  // frame 3 at 6 s, frame 5 at 10 s: the second frame is 4 s away
  io::SourceOptions o;
  o.paced = true;
  io::ImageSequenceSource src(dir.string(), o, p);
  Frame f;
  REQUIRE(src.next(f) == io::ReadStatus::Frame);
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    src.interrupt();
  });
  auto t0 = std::chrono::steady_clock::now();
  CHECK(src.next(f) == io::ReadStatus::Timeout);
  double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stopper.join();
  CHECK(waited < 1.0);
  CHECK(f.index == 0);  // nothing delivered
}

TEST_CASE("image sequence errors name the folder and the file") {
  CHECK(error_of("/nonexistent/seq").find("not a folder") != std::string::npos);
  auto empty = test::scratch_dir("seq-empty");
  CHECK(error_of(empty).find("no frames") != std::string::npos);

  auto dir = make_sequence("seq-nodepth");
  fs::remove(dir / "000005_depth.png");
  CHECK(error_of(dir).find("000005.png has no 000005_depth.png") != std::string::npos);

  dir = make_sequence("seq-nomask");
  fs::remove(dir / "000010_mask.png");
  CHECK(error_of(dir).find("2 of 3 frames have a mask image, but 000010_depth.png has none") != std::string::npos);

  dir = make_sequence("seq-dup");
  fs::copy(dir / "000003_depth.png", dir / "3_depth.png");
  CHECK(error_of(dir).find("two frames numbered 3") != std::string::npos);

  dir = make_sequence("seq-8bit");
  fs::copy(dir / "000003.png", dir / "000003_depth.png", fs::copy_options::overwrite_existing);
  CHECK(error_of(dir).find("000003_depth.png' is not a 16-bit PNG") != std::string::npos);

  dir = make_sequence("seq-xml");
  test::write_text(dir / "000003_camera.xml", "<opencv_storage><intrinsic><rows>3</rows><cols>3</cols><data>1 2 3</data>"
                                        "</intrinsic></opencv_storage>");
  CHECK(error_of(dir).find("000003_camera.xml': <intrinsic> data holds 3 numbers") != std::string::npos);
  test::write_text(dir / "000003_camera.xml", "<opencv_storage><R></R></opencv_storage>");
  CHECK(error_of(dir).find("no <intrinsic> matrix") != std::string::npos);

  dir = make_sequence("seq-json");
  test::write_text(dir / "intrinsics.json", R"({"width": 640, "height": 480, "fx": 1, "fy": 1, "cx": 0, "cy": 0})");
  CHECK(error_of(dir).find("is for 640x480 images, the depth images are 4x2") != std::string::npos);
  test::write_text(dir / "intrinsics.json", R"({"width": 4, "height": 2, "intrinsic_matrix": [1, 2]})");
  CHECK(error_of(dir).find("intrinsic_matrix has 2 values") != std::string::npos);
  test::write_text(dir / "intrinsics.json", "{\"width\": 4,");
  CHECK(error_of(dir).find("not valid JSON") != std::string::npos);

  // A frame of another size is an Error from next(), naming the file; the source goes on after it.
  dir = make_sequence("seq-size");
  io::write_png16((dir / "000005_depth.png").string(), io::Image16{2, 2, {1, 2, 3, 4}});
  io::ImageSequenceSource src(dir.string(), {});
  Frame f;
  CHECK(src.next(f) == io::ReadStatus::Frame);
  CHECK(src.next(f) == io::ReadStatus::Error);
  CHECK(src.error().find("000005_depth.png' is 2x2, the sequence is 4x2") != std::string::npos);
  CHECK(src.next(f) == io::ReadStatus::Frame);
  CHECK(src.next(f) == io::ReadStatus::End);
}
