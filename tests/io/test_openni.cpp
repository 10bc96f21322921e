// OpenNiSource on OpenNI2's Dummy device (the live path without hardware), OniRecorder, .oni
// playback, and the error messages for a bad serial and a missing or broken .oni file.
#include "actiond/core/error.hpp"
#include "actiond/io/oni_recorder.hpp"
#include "actiond/io/openni_source.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <string>

using namespace actiond;
using namespace actiond::io;

// OpenNI2 2.2 and its drivers leak small allocations by design (e.g. Dummy's video-mode tables,
// the player's node records); they are not ours to fix, so LeakSanitizer ignores stacks in them.
// (A hook LeakSanitizer reads at startup; it only concerns these libraries.)
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libOpenNI2.so\nleak:libDummyDevice.so\nleak:libOniFile.so\nleak:libPS1080.so\nleak:libPSLink.so\n";
}

namespace {

// One Dummy session for the whole test process. Opening Dummy again after closing it crashed
// inside libOpenNI2 (a Dummy frame thread raising a frame) in this sanitized test binary, though
// not in a plain program making the same calls; cause not found. The
// daemon opens a camera once, so the tests share one session too. It is opened asking for a mode
// Dummy does not have (640x480@60), to check the closest-mode choice.
OpenNiSource* shared_dummy() {
  static std::unique_ptr<OpenNiSource> src;
  static std::string why;
  static bool tried = false;
  if (!tried) {
    tried = true;
    SourceOptions opt;
    opt.width = 640, opt.height = 480, opt.fps = 60;
    try {
      src = std::make_unique<OpenNiSource>(parse_source_uri("openni://Dummy"), opt);
    } catch (const InputError& e) {
      why = e.what();
    }
  }
  if (!src)
    MESSAGE("SKIP: OpenNI2 cannot open its Dummy device on this machine (libOpenNI2 needs "
            "OpenNI2/Drivers/libDummyDevice.so next to it): "
            << why);
  return src.get();
}

}  // namespace

TEST_CASE("openni: Dummy device delivers synthetic 320x240 depth and colour with increasing ns timestamps") {
  auto* src = shared_dummy();
  if (!src) return;
  CHECK(src->is_live());
  CHECK_FALSE(src->is_playback());
  CHECK(src->has_depth());
  CHECK(src->has_color());
  CHECK(src->depth_mode() == "320x240@30 DEPTH_1_MM");
  CHECK(src->color_mode() == "320x240@30 RGB888");
  CHECK_FALSE(src->registered());  // Dummy cannot register; colour has the same size anyway
  CHECK(src->nominal_fps() == doctest::Approx(30));
  // Dummy reports no field of view: the Kinect's 58.5 x 45.6 degrees are assumed.
  const CameraIntrinsics k = src->intrinsics();
  CHECK(k.width == 320);
  CHECK(k.height == 240);
  CHECK(k.fx == doctest::Approx(320 / (2 * std::tan(58.5 * M_PI / 360))).epsilon(1e-6));
  CHECK(k.fy == doctest::Approx(240 / (2 * std::tan(45.6 * M_PI / 360))).epsilon(1e-6));
  CHECK(k.cx == doctest::Approx(159.5));

  Frame f;
  int64_t prev_ts = -1;
  int frames = 0, timeouts = 0;
  const uint64_t first_index = [&] {  // the shared session may have delivered frames before
    ReadStatus st = ReadStatus::Timeout;
    for (int i = 0; i < 100 && st != ReadStatus::Frame; ++i) st = src->next(f);
    REQUIRE(st == ReadStatus::Frame);
    prev_ts = f.timestamp_ns;
    return f.index + 1;
  }();
  while (frames < 8 && timeouts < 100) {
    const ReadStatus st = src->next(f);
    if (st == ReadStatus::Timeout) {
      ++timeouts;
      continue;
    }
    REQUIRE(st == ReadStatus::Frame);
    CHECK(f.index == first_index + uint64_t(frames));
    REQUIRE(f.depth.width == 320);
    REQUIRE(f.depth.height == 240);
    CHECK(f.depth.unit_m == doctest::Approx(0.001f));
    REQUIRE(f.color.width == 320);
    REQUIRE(f.color.height == 240);
    REQUIRE(f.color.data.size() == 320u * 240u * 3u);
    // What the Dummy driver draws: its first depth row is 2000 mm, the first colour pixel blue 255.
    CHECK(f.depth.at(0, 0) == 2000);
    CHECK(f.depth.at(0, 319) == 2000);
    CHECK(f.color.at(0, 0)[2] == 255);
    // Its clock ticks 33000 us per frame: ns, strictly increasing, a multiple of 33 ms.
    CHECK(f.timestamp_ns > prev_ts);
    CHECK(f.timestamp_ns % 33'000'000 == 0);
    prev_ts = f.timestamp_ns;
    ++frames;
  }
  CHECK(frames == 8);
}

TEST_CASE("openni: the closest supported mode is used when the requested one does not exist") {
  auto* src = shared_dummy();  // asked for 640x480@60
  if (!src) return;
  CHECK(src->depth_mode() == "320x240@30 DEPTH_1_MM");  // Dummy's only modes
  CHECK(src->color_mode() == "320x240@30 RGB888");
  CHECK(src->intrinsics().width == 320);
}

TEST_CASE("openni: interrupt() makes the next wait return without a frame") {
  auto* src = shared_dummy();
  if (!src) return;
  Frame f;
  src->interrupt();
  CHECK(src->next(f) == ReadStatus::Timeout);
  CHECK(f.depth.empty());
  // It is one-shot: capture goes on afterwards.
  ReadStatus st = ReadStatus::Timeout;
  for (int i = 0; i < 100 && st == ReadStatus::Timeout; ++i) st = src->next(f);
  CHECK(st == ReadStatus::Frame);
}

TEST_CASE("openni: a serial that no device has is an InputError naming it") {
  try {
    OpenNiSource src(parse_source_uri("openni://NO-SUCH-SERIAL-42"), {});
    FAIL("opened a device that does not exist");
  } catch (const InputError& e) {
    const std::string msg = e.what();
    CHECK(msg.find("openni://NO-SUCH-SERIAL-42") != std::string::npos);
    CHECK(msg.find("no OpenNI2 device has the serial or URI 'NO-SUCH-SERIAL-42'") != std::string::npos);
    // Without hardware the list of connected devices is empty and says so.
    if (list_openni_devices().empty()) CHECK(msg.find("no OpenNI2 devices are connected") != std::string::npos);
  }
}

TEST_CASE("openni: a missing or broken .oni file is an InputError naming the file") {
  const auto dir = actiond::test::scratch_dir("openni-errors");
  const std::string missing = (dir / "absent.oni").string();
  try {
    OpenNiSource src(parse_source_uri(missing), {});
    FAIL("opened a file that does not exist");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()) == missing + ": no such .oni file");
  }
  const std::string junk = (dir / "junk.oni").string();
  std::ofstream(junk) << "this is not an ONI recording\n";
  try {
    OpenNiSource src(parse_source_uri(junk), {});
    FAIL("opened a file that is not a recording");
  } catch (const InputError& e) {
    const std::string msg = e.what();
    CHECK(msg.find(junk + ": OpenNI2 cannot play this file") == 0);
  }
}

TEST_CASE("openni: Dummy recorded to .oni by OpenNI2's Recorder, then played back") {
  const auto dir = actiond::test::scratch_dir("openni-record");
  const std::string path = (dir / "dummy.oni").string();
  int pulled = 0;
  {
    auto* src = shared_dummy();
    if (!src) return;
    OniRecorder rec(*src, path);
    Frame f;
    for (int i = 0; i < 200 && pulled < 15; ++i)
      if (src->next(f) == ReadStatus::Frame) ++pulled;
    rec.close();
  }
  REQUIRE(pulled == 15);
  REQUIRE(std::filesystem::file_size(path) > 1000);

  SourceOptions opt;
  opt.paced = false;
  OpenNiSource play(parse_source_uri(path), opt);
  CHECK(play.is_playback());
  CHECK_FALSE(play.is_live());
  // The recorder is fed by the driver from the moment its writer thread has started, so the file
  // holds the frames Dummy produced while we recorded: about as many as we pulled (the first one
  // or two we read may predate the start, a few more may arrive before close).
  CHECK(play.frame_count() >= 15 - 5);
  CHECK(play.frame_count() <= 15 + 5);
  CHECK(play.depth_mode() == "320x240@30 DEPTH_1_MM");
  CHECK(play.color_mode() == "320x240@30 RGB888");

  Frame f;
  ReadStatus st = ReadStatus::Timeout;
  int played = 0;
  int64_t prev_ts = -1;
  bool increasing = true;
  for (int i = 0; i < 2000; ++i) {
    st = play.next(f);
    if (st == ReadStatus::Frame) {
      ++played;
      increasing = increasing && f.timestamp_ns > prev_ts;
      prev_ts = f.timestamp_ns;
      CHECK(f.depth.width == 320);
      CHECK(f.color.width == 320);
    } else if (st != ReadStatus::Timeout) {
      break;
    }
  }
  if (st == ReadStatus::Error && played == 0) {
    // OpenNI2 2.2 plays no frame of a stream recorded without a cropping property, and Dummy
    // reports none (README, OpenNI2 section). The source must say exactly that. Frame-by-frame
    // playback is checked on recordings of our virtual camera (test_openni_virtual.cpp).
    CHECK(play.error().find("no cropping property") != std::string::npos);
    CHECK(play.error().find("Dummy") != std::string::npos);
    MESSAGE("NOTE: OpenNI2's player delivers no frames of this Dummy recording (no cropping property); "
            "frame-by-frame playback is checked on the virtual camera (test_openni_virtual.cpp): "
            << play.error());
  } else {
    CHECK(st == ReadStatus::End);
    CHECK(played == play.frame_count());
    CHECK(increasing);
    CHECK(play.next(f) == ReadStatus::End);  // and it stays at the end
  }
}
