#include "actiond/core/error.hpp"
#include "actiond/io/image_file.hpp"
#include "actiond/io/tum_source.hpp"
#include "test_support.hpp"

#include <algorithm>
#include <fstream>

using namespace actiond;
namespace fs = std::filesystem;

namespace {


std::vector<io::TumEntry> entries(std::initializer_list<double> ts) {
  std::vector<io::TumEntry> v;
  for (double t : ts) v.push_back({t, std::to_string(t)});
  return v;
}

// rgb at 0, 0.033, 0.066, 0.1; depth at 0.005, 0.03, 0.07, 0.5 (4x3 pixels, value 100 * k + 1).
fs::path make_tum(const std::string& name) {
  auto dir = test::scratch_dir(name);
  fs::create_directories(dir / "rgb");
  fs::create_directories(dir / "depth");
  std::string rgb = "# color images\n# timestamp filename\n", depth = "# depth maps\n";
  const double tr[] = {0, 0.033, 0.066, 0.1}, td[] = {0.005, 0.03, 0.07, 0.5};
  for (int k = 0; k < 4; ++k) {
    std::string rn = "rgb/" + std::to_string(k) + ".png", dn = "depth/" + std::to_string(k) + ".png";
    io::write_png((dir / rn).string(), io::Image8{4, 3, 3, std::vector<uint8_t>(36, uint8_t(10 + k))});
    io::write_png16((dir / dn).string(), io::Image16{4, 3, std::vector<uint16_t>(12, uint16_t(100 * k + 1))});
    rgb += std::to_string(tr[k]) + " " + rn + "\n";
    depth += std::to_string(td[k]) + " " + dn + "\r\n";
  }
  test::write_text(dir / "rgb.txt", rgb);
  test::write_text(dir / "depth.txt", depth);
  return dir;
}

}  // namespace

TEST_CASE("TUM tum-frame: one real frame, value / 5000 = metres, intrinsics from camera_primesense.json") {
  ACTIOND_REQUIRE_DATA("tum-frame");
  io::TumSource src(test::shared_data("tum-frame").string(), {});
  CHECK(src.frame_count() == 1);
  CHECK(src.has_color());
  CHECK(src.intrinsics() == CameraIntrinsics{640, 480, 525.0, 525.0, 319.5, 239.5});
  CHECK(src.intrinsics_source().find("camera_primesense.json") != std::string::npos);
  Frame f;
  REQUIRE(src.next(f) == io::ReadStatus::Frame);
  CHECK(f.timestamp_ns == 0);
  REQUIRE(f.depth.width == 640);
  REQUIRE(f.depth.height == 480);
  REQUIRE(f.color.width == 640);
  CHECK(f.depth.unit_m == 0.0002f);
  uint16_t lo = 65535, hi = 0;
  size_t valid = 0;
  for (uint16_t d : f.depth.data)
    if (d) lo = std::min(lo, d), hi = std::max(hi, d), ++valid;
  // The data's own description: range 7320-46655, i.e. 1.46-9.33 m.
  CHECK(lo == 7320);
  CHECK(hi == 46655);
  CHECK(lo * f.depth.unit_m == doctest::Approx(1.464));
  CHECK(double(valid) / f.depth.data.size() > 0.5);
  double mean = 0;
  for (uint8_t c : f.color.data) mean += c;
  mean /= f.color.data.size();
  CHECK(mean > 30);  // a lit office, not a black or blank image
  CHECK(mean < 220);
  CHECK(src.next(f) == io::ReadStatus::End);
}

TEST_CASE("TUM association follows associate.py: closest pairs first, each image once, within the limit") {
  auto pairs = io::associate_tum(entries({0, 0.033, 0.066, 0.1}), entries({0.005, 0.03, 0.07, 0.5}), 0.02);
  CHECK(pairs == std::vector<std::pair<size_t, size_t>>{{0, 0}, {1, 1}, {2, 2}});
  // Two rgb images near one depth image: the closer one gets it.
  CHECK(io::associate_tum(entries({0.0, 0.01}), entries({0.008}), 0.02) ==
        std::vector<std::pair<size_t, size_t>>{{1, 0}});
  CHECK(io::associate_tum(entries({0.0}), entries({0.03}), 0.02).empty());
  CHECK(io::associate_tum(entries({0.0}), entries({0.03}), 0.05).size() == 1);
}

TEST_CASE("TUM folder: frames, colour, loop, depth only, freiburg intrinsics by name") {
  auto dir = make_tum("tum-small");
  io::SourceOptions o;
  o.loop = true;
  io::TumSource src(dir.string(), o);
  REQUIRE(src.frame_count() == 3);
  CHECK(src.intrinsics() == CameraIntrinsics{640, 480, 525, 525, 319.5, 239.5}.scaled(4, 3));
  Frame f;
  const int64_t times[] = {5000000, 30000000, 70000000};
  for (int k = 0; k < 3; ++k) {
    CAPTURE(k);
    REQUIRE(src.next(f) == io::ReadStatus::Frame);
    CHECK(f.timestamp_ns == times[k]);  // the depth timestamp
    CHECK(f.depth.at(2, 3) == 100 * k + 1);
    CHECK(int(f.color.at(2, 3)[0]) == 10 + k);
  }
  REQUIRE(src.next(f) == io::ReadStatus::Frame);  // looped: span 0.065 s + one period (1 / 30.77 fps)
  CHECK(f.index == 3);
  CHECK(double(f.timestamp_ns) == doctest::Approx(5e6 + 65e6 + 32.5e6).epsilon(1e-6));
  CHECK(f.depth.at(0, 0) == 1);

  fs::remove(dir / "rgb.txt");
  io::TumSource depth_only(dir.string(), {});
  CHECK(depth_only.frame_count() == 4);
  CHECK(!depth_only.has_color());
  REQUIRE(depth_only.next(f) == io::ReadStatus::Frame);
  CHECK(f.color.empty());

  auto fr1 = test::scratch_dir("rgbd_dataset_freiburg1_xyz");
  fs::copy(dir, fr1, fs::copy_options::recursive);
  io::TumSource named(fr1.string(), {});
  CHECK(named.intrinsics().fx == doctest::Approx(517.3 * 4 / 640));
  CHECK(named.intrinsics_source() == "TUM freiburg1");

  auto q = io::TumParams::from_uri({{"max_difference_s", "0.05"}});
  CHECK(q.max_difference_s == 0.05);
}

TEST_CASE("TUM errors name the folder, the file and the line") {
  CHECK_THROWS_WITH_AS(io::TumSource("/nonexistent/tum", {}), doctest::Contains("not a folder"), InputError);
  auto empty = test::scratch_dir("tum-empty");
  CHECK_THROWS_WITH_AS(io::TumSource(empty.string(), {}), doctest::Contains("no depth.txt"), InputError);
  test::write_text(empty / "depth.txt", "# nothing\n");
  CHECK_THROWS_WITH_AS(io::TumSource(empty.string(), {}), doctest::Contains("depth.txt': no entries"), InputError);

  auto dir = make_tum("tum-badline");
  test::write_text(dir / "rgb.txt", "# color\n0.0 rgb/0.png\n0.1x rgb/1.png\n");
  CHECK_THROWS_WITH_AS(io::TumSource(dir.string(), {}),
                       doctest::Contains("rgb.txt': line 3: expected 'timestamp filename', found '0.1x rgb/1.png'"),
                       InputError);
  test::write_text(dir / "rgb.txt", "0.0 rgb/0.png extra\n");
  CHECK_THROWS_WITH_AS(io::TumSource(dir.string(), {}), doctest::Contains("line 1: expected"), InputError);
  test::write_text(dir / "rgb.txt", "5.0 rgb/0.png\n");
  CHECK_THROWS_WITH_AS(io::TumSource(dir.string(), {}), doctest::Contains("no rgb and depth images within 0.02"),
                       InputError);

  dir = make_tum("tum-json");
  test::write_text(dir / "camera.json", R"({"width": 640, "height": 480, "intrinsic_matrix": [525, 0, 0, 0, 525, 0, 319.5, 239.5, 1]})");
  CHECK_THROWS_WITH_AS(io::TumSource(dir.string(), {}), doctest::Contains("camera.json is for 640x480 images"),
                       InputError);

  dir = make_tum("tum-missing");
  fs::remove(dir / "depth" / "0.png");
  CHECK_THROWS_WITH_AS(io::TumSource(dir.string(), {}), doctest::Contains("depth/0.png"), InputError);

  // Images that break later are an Error from next(), naming the file; the source goes on.
  dir = make_tum("tum-later");
  fs::remove(dir / "rgb" / "1.png");
  io::write_png16((dir / "depth" / "2.png").string(), io::Image16{2, 2, {1, 2, 3, 4}});
  io::TumSource src(dir.string(), {});
  Frame f;
  CHECK(src.next(f) == io::ReadStatus::Frame);
  CHECK(src.next(f) == io::ReadStatus::Error);
  CHECK(src.error().find("rgb/1.png") != std::string::npos);
  CHECK(src.next(f) == io::ReadStatus::Error);
  CHECK(src.error().find("depth/2.png' is 2x2, expected 4x3") != std::string::npos);
  CHECK(src.next(f) == io::ReadStatus::End);
}
