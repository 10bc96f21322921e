#include "actiond/core/error.hpp"
#include "actiond/io/pcd_source.hpp"
#include "test_support.hpp"

#include <cmath>
#include <fstream>

using namespace actiond;
namespace fs = std::filesystem;

namespace {


std::string ascii_pcd(int width, int height, const std::string& points, bool color = true) {
  return std::string("FIELDS x y z") + (color ? " rgb" : "") + "\nSIZE 4 4 4" + (color ? " 4" : "") + "\nTYPE F F F" +
         (color ? " U" : "") + "\nWIDTH " + std::to_string(width) + "\nHEIGHT " + std::to_string(height) +
         "\nDATA ascii\n" + points;
}

}  // namespace

TEST_CASE("PCD source pcd-desk: fitted Kinect intrinsics, depth and colour images, grabber times") {
  ACTIOND_REQUIRE_DATA("pcd-desk");
  io::PcdSource src(test::shared_data("pcd-desk").string(), {});
  CHECK(src.frame_count() == 3);
  CHECK(src.organised_grid());
  const CameraIntrinsics k = src.intrinsics();
  CHECK(k.width == 640);
  CHECK(k.height == 480);
  // The points lie exactly on the rays of fx = fy = 525 with the principal point at (320, 240), half a
  // pixel off the 319.5 / 239.5 the data README gives: PCL's OpenNI grabber puts the centre at
  // (width >> 1, height >> 1).
  CHECK(k.fx == doctest::Approx(525.0).epsilon(1e-4));
  CHECK(k.fy == doctest::Approx(525.0).epsilon(1e-4));
  CHECK(k.cx == doctest::Approx(320.0).epsilon(1e-4));
  CHECK(k.cy == doctest::Approx(240.0).epsilon(1e-4));
  CHECK(src.fit_rms_px() < 0.001);
  MESSAGE("pcd-desk fit: fx " << k.fx << " fy " << k.fy << " cx " << k.cx << " cy " << k.cy << " rms "
                              << src.fit_rms_px() << " px");
  // Frame times from the PCL grabber names (…142255.814212, …142256.068683, …142256.332395).
  const int64_t times[] = {0, 254471000, 518183000};
  const size_t valid[] = {271575, 271395, 271328};
  Frame f;
  for (int i = 0; i < 3; ++i) {
    CAPTURE(i);
    REQUIRE(src.next(f) == io::ReadStatus::Frame);
    CHECK(f.timestamp_ns == times[i]);
    CHECK(f.index == uint64_t(i));
    REQUIRE(f.depth.width == 640);
    REQUIRE(f.color.width == 640);
    CHECK(f.depth.unit_m == 0.001f);
    size_t nonzero = 0;
    for (uint16_t d : f.depth.data) nonzero += d != 0;
    CHECK(nonzero == valid[i]);  // every valid point of the cloud is one depth pixel
    if (i == 0) {                // centre pixel, from an independent decoder: z 0.854 m, rgb 7a 78 72
      CHECK(f.depth.at(240, 320) == 854);
      CHECK(int(f.color.at(240, 320)[0]) == 0x7a);
      CHECK(int(f.color.at(240, 320)[1]) == 0x78);
      CHECK(int(f.color.at(240, 320)[2]) == 0x72);
    }
  }
  CHECK(src.next(f) == io::ReadStatus::End);
  CHECK(src.nominal_fps() == doctest::Approx(2 / 0.518183));
}

TEST_CASE("PCD source: unorganised clouds are projected with the default intrinsics, nearest point wins") {
  auto dir = test::scratch_dir("pcd-source-unorg");
  // Points at pixel (col 100, row 50) at 2 m and 1 m, one at (col 600, row 400) at 3 m, one behind the camera,
  // one outside the image. rgb 0xff0000, 0x00ff00, 0x0000ff.
  auto px = [](double col, double row, double z) {
    char b[128];
    std::snprintf(b, sizeof b, "%.7f %.7f %.7f", (col - 319.5) * z / 525, (row - 239.5) * z / 525, z);
    return std::string(b);
  };
  test::write_text(dir / "b.pcd", ascii_pcd(5, 1,
                                      px(100, 50, 2) + " 16711680\n" + px(100, 50, 1) + " 65280\n" + px(600, 400, 3) +
                                          " 255\n0 0 -1 255\n" + px(-50, 10, 1) + " 255\n"));
  test::write_text(dir / "a.pcd", ascii_pcd(1, 1, px(10, 10, 0.5) + " 0\n"));
  io::PcdSourceParams p;
  p.fps = 4;
  io::PcdSource src(dir.string(), {}, p);
  CHECK(!src.organised_grid());
  CHECK(src.intrinsics() == CameraIntrinsics{});
  Frame f;
  REQUIRE(src.next(f) == io::ReadStatus::Frame);  // a.pcd first (sorted by name)
  CHECK(f.depth.at(10, 10) == 500);
  CHECK(f.timestamp_ns == 0);
  REQUIRE(src.next(f) == io::ReadStatus::Frame);
  CHECK(f.timestamp_ns == 250000000);  // index / fps: the names carry no times
  CHECK(f.depth.at(50, 100) == 1000);
  CHECK(int(f.color.at(50, 100)[1]) == 255);  // the nearer, green point
  CHECK(int(f.color.at(50, 100)[0]) == 0);
  CHECK(f.depth.at(400, 600) == 3000);
  CHECK(int(f.color.at(400, 600)[2]) == 255);
  size_t nonzero = 0;
  for (uint16_t d : f.depth.data) nonzero += d != 0;
  CHECK(nonzero == 2);
  CHECK(src.next(f) == io::ReadStatus::End);
}

TEST_CASE("PCD source: an organised cloud off a pinhole grid is projected; no colour field, no colour image") {
  auto dir = test::scratch_dir("pcd-source-grid");
  std::string pts;
  for (int i = 0; i < 200; ++i)  // 20 x 10 organised, but the points are scattered (not on their pixel rays)
    pts += std::to_string(((i * 37) % 101) * 0.01 - 0.5) + " " + std::to_string(((i * 53) % 89) * 0.01 - 0.4) + " 2\n";
  test::write_text(dir / "scatter.pcd", ascii_pcd(20, 10, pts, false));
  io::PcdSource src((dir / "scatter.pcd").string(), {});
  CHECK(!src.organised_grid());
  CHECK(src.fit_rms_px() > 0.5);
  Frame f;
  REQUIRE(src.next(f) == io::ReadStatus::Frame);
  CHECK(f.depth.width == 640);
  CHECK(f.color.empty());
  size_t nonzero = 0;
  for (uint16_t d : f.depth.data) nonzero += d == 2000;
  CHECK(nonzero > 150);  // a few share a pixel
}

TEST_CASE("PCD grabber file-name times") {
  auto t = io::pcd_name_time_ns("/x/frame_20121214T142255.814212.pcd");
  REQUIRE(t);
  CHECK(*t == 1355494975814212000LL);  // 2012-12-14 14:22:55.814212 UTC
  CHECK(io::pcd_name_time_ns("frame_19700101T000001.pcd") == 1000000000LL);
  CHECK(!io::pcd_name_time_ns("frame_20121314T142255.814212.pcd"));  // month 13
  CHECK(!io::pcd_name_time_ns("cloud_0001.pcd"));
  CHECK(!io::pcd_name_time_ns("frame_20121214T142255.81x.pcd"));
}

TEST_CASE("PCD source errors name the path and the file") {
  CHECK_THROWS_WITH_AS(io::PcdSource("/nonexistent/a.pcd", {}), doctest::Contains("no such file or folder"),
                       InputError);
  auto empty = test::scratch_dir("pcd-source-empty");
  CHECK_THROWS_WITH_AS(io::PcdSource(empty.string(), {}), doctest::Contains("no .pcd files"), InputError);
  auto dir = test::scratch_dir("pcd-source-bad");
  test::write_text(dir / "bad.pcd", "FIELDS x y\n");
  CHECK_THROWS_WITH_AS(io::PcdSource(dir.string(), {}), doctest::Contains("bad.pcd': line 1"), InputError);

  // A broken second file is an Error from next() naming it; the source goes on after it.
  dir = test::scratch_dir("pcd-source-second");
  test::write_text(dir / "1.pcd", ascii_pcd(1, 1, "0 0 1 0\n"));
  test::write_text(dir / "2.pcd", ascii_pcd(2, 1, "0 0 1 0\n"));
  test::write_text(dir / "3.pcd", ascii_pcd(1, 1, "0 0 2 0\n"));
  io::PcdSource src(dir.string(), {});
  Frame f;
  CHECK(src.next(f) == io::ReadStatus::Frame);
  CHECK(src.next(f) == io::ReadStatus::Error);
  CHECK(src.error().find("2.pcd': line 7: file ends after 1 of 2 ascii points") != std::string::npos);
  CHECK(src.next(f) == io::ReadStatus::Frame);
  CHECK(f.depth.at(240, 320) == 2000);
  CHECK(f.index == 1);
  CHECK(src.next(f) == io::ReadStatus::End);
}
