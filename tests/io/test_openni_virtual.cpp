// OpenNI2 end to end on our test-only virtual camera (tests/io/oni_virtual_driver/): live capture
// through a non-Dummy driver (URI, first device, serial, modes, registration, frame sync, field of
// view), an .oni written by OpenNI2's own Recorder and played back frame by frame (fast, paced,
// looped), and OpenNI2's unplug event with ReconnectingSource.
//
// OpenNI2 loads drivers only from OpenNI2/Drivers next to libOpenNI2.so, and this test process has
// already initialised OpenNI2 with the system's drivers (the Dummy tests). So the parent test lays
// out a scratch folder (libOpenNI2.so.0, OpenNI2/Drivers/{libOniFile.so.0, our driver}) and runs
// this same binary again as a child with LD_LIBRARY_PATH pointing there; the child runs the test
// cases named "openni virtual camera (child): ...", which are skipped in a normal run.
#include "actiond/core/error.hpp"
#include "actiond/io/oni_recorder.hpp"
#include "actiond/io/openni_source.hpp"
#include "actiond/io/reconnecting_source.hpp"
#include "oni_virtual_driver/pattern.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <OniCAPI.h>
#include <dlfcn.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

using namespace actiond;
using namespace actiond::io;
namespace fs = std::filesystem;
namespace vc = actiond::test::virtual_camera;

namespace {

constexpr const char* kChildEnv = "ACTIOND_ONI_VIRTUAL_CHILD";  // the child's scratch folder
bool in_child() { return std::getenv(kChildEnv) != nullptr; }
fs::path child_dir() { return std::getenv(kChildEnv); }

const std::string kCameraUri = std::string("openni://") + vc::kUri;


// Frame `f` holds depth frame `nd` and colour frame `nc` of the pattern, at `w` x `h`.
void check_pattern(const Frame& f, uint32_t nd, uint32_t nc, int w, int h) {
  REQUIRE(f.depth.width == w);
  REQUIRE(f.depth.height == h);
  REQUIRE(f.color.width == w);
  REQUIRE(f.color.height == h);
  CHECK(f.depth.unit_m == doctest::Approx(0.001f));
  long bad_depth = 0, bad_color = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (f.depth.at(y, x) != vc::depth_at(nd, x, y)) ++bad_depth;
      uint8_t rgb[3];
      vc::color_at(nc, x, y, rgb);
      const uint8_t* c = f.color.at(y, x);
      if (c[0] != rgb[0] || c[1] != rgb[1] || c[2] != rgb[2]) ++bad_color;
    }
  CHECK_MESSAGE(bad_depth == 0,
                "depth frame " << nd << ": " << bad_depth << " pixels differ from the pattern");
  CHECK_MESSAGE(bad_color == 0,
                "colour frame " << nc << ": " << bad_color << " pixels differ from the pattern");
}

// The pattern's frame numbers stamped in the first pixels of depth and colour.
uint32_t depth_stamp(const Frame& f) { return vc::depth_stamp(&f.depth.data[0]); }
uint32_t color_stamp(const Frame& f) {
  CHECK(f.color.at(0, 0)[2] == 0x5a);
  return vc::color_stamp(f.color.at(0, 0));
}
// Live frames: with frame sync on (the virtual camera has it), depth and colour of one frame
// number; returns it.
uint32_t live_stamp(const Frame& f) {
  const uint32_t d = depth_stamp(f), c = color_stamp(f);
  CHECK_MESSAGE(d == c, "depth frame " << d << " paired with colour frame " << c);
  return d;
}

ReadStatus next_frame(FrameSource& src, Frame& f, int max_timeouts = 200) {
  ReadStatus st = ReadStatus::Timeout;
  for (int i = 0; i < max_timeouts && st == ReadStatus::Timeout; ++i) st = src.next(f);
  return st;
}

// Records `frames` live frames of the virtual camera to `path` with OpenNI2's Recorder.
void record(const std::string& path, int frames) {
  SourceOptions opt;
  opt.width = 320, opt.height = 240;
  OpenNiSource live(parse_source_uri(kCameraUri), opt);
  OniRecorder rec(live, path);
  Frame f;
  for (int i = 0; i < frames; ++i) REQUIRE(next_frame(live, f) == ReadStatus::Frame);
  rec.close();
}

struct Played {
  long frames = 0;
  double wall_s = 0, span_s = 0;  // wall time of the playback; recorded time from first to last frame
};

// Plays `path` to its end, checking every frame.
// OpenNI2's Recorder numbers each stream from 1 at its own first recorded frame (and rebases its
// timestamps the same way), so when recording started between a depth frame and its colour
// partner, colour is one pattern frame off depth for the whole file: the pairs are recorded
// frame k of each stream, and that offset is constant. Fast playback delivers every recorded
// frame; paced playback runs on the player's clock and drops what a slow consumer misses, so
// there frames need only come in order.
Played play_and_check(const std::string& path, const SourceOptions& opt) {
  auto src = open_source(parse_source_uri(path), opt);
  CHECK_FALSE(src->is_live());
  const long n_file = src->frame_count();
  REQUIRE(n_file > 0);
  Frame f;
  Played p;
  uint32_t first = 0, prev = 0;
  int64_t offset = 0, first_ts = 0;
  const auto t0 = std::chrono::steady_clock::now();
  ReadStatus st;
  while ((st = next_frame(*src, f)) == ReadStatus::Frame) {
    const uint32_t n = depth_stamp(f), nc = color_stamp(f);
    if (p.frames == 0) {
      first = prev = n, offset = int64_t(nc) - int64_t(n), first_ts = f.timestamp_ns;
      CHECK(std::abs(offset) <= 1);
      if (!opt.paced) CHECK(first_ts == 0);  // the Recorder rebased time to the first frame
    } else if (opt.paced) {
      CHECK(n > prev);
    } else {
      CHECK(n == prev + 1);  // in order, none lost, none repeated
    }
    CHECK(int64_t(nc) - int64_t(n) == offset);
    CHECK(f.index == uint64_t(p.frames));
    CHECK(f.timestamp_ns - first_ts == int64_t(n - first) * int64_t(vc::kPeriodUs) * 1000);
    check_pattern(f, n, nc, 320, 240);
    p.span_s = double(f.timestamp_ns - first_ts) * 1e-9;
    prev = n;
    ++p.frames;
    if (p.frames > n_file + 5) break;  // a player that does not stop
  }
  p.wall_s = test::seconds_since(t0);
  CHECK_MESSAGE(st == ReadStatus::End, src->error());
  if (opt.paced)
    CHECK(p.frames <= n_file);
  else
    CHECK(p.frames == n_file);
  CHECK(src->next(f) == ReadStatus::End);  // and it stays at the end
  // Fast: only the longer stream's last frame or two, past the shorter one's end, go unpaired.
  if (auto* ni = dynamic_cast<OpenNiSource*>(src.get()); ni && !opt.paced) CHECK(ni->dropped_unpaired() <= 2);
  return p;
}

// libOpenNI2.so as loaded by this process, and the file driver next to it.
bool find_openni(fs::path& lib, fs::path& file_driver, std::string& why) {
  Dl_info info{};
  if (!dladdr(reinterpret_cast<void*>(&oniInitialize), &info) || !info.dli_fname) {
    why = "cannot tell where libOpenNI2.so was loaded from";
    return false;
  }
  lib = fs::canonical(info.dli_fname);
  for (const char* name : {"libOniFile.so.0", "libOniFile.so"}) {
    file_driver = lib.parent_path() / "OpenNI2" / "Drivers" / name;
    if (fs::exists(file_driver)) return true;
  }
  why = "OpenNI2's file driver (libOniFile.so.0) is not in " +
        (lib.parent_path() / "OpenNI2" / "Drivers").string();
  return false;
}

}  // namespace

TEST_CASE(
    "openni: the virtual camera, recorded with OpenNI2's Recorder and played back (in a child process)") {
  std::string why;
  fs::path lib, file_driver;
  const fs::path driver = ACTIOND_ONI_VIRTUAL_CAMERA;
  if (!find_openni(lib, file_driver, why) || !fs::exists(driver)) {
    MESSAGE("SKIP: " << (why.empty() ? driver.string() + " was not built" : why));
    return;
  }
  const fs::path dir = actiond::test::scratch_dir("openni-virtual");
  const fs::path layout = dir / "openni";
  fs::create_directories(layout / "OpenNI2" / "Drivers");
  fs::copy_file(lib, layout / "libOpenNI2.so.0");
  fs::copy_file(file_driver, layout / "OpenNI2" / "Drivers" / "libOniFile.so.0");
  fs::copy_file(driver, layout / "OpenNI2" / "Drivers" / driver.filename());

  // This binary again, only the child's test cases, OpenNI2 from the scratch layout.
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  std::vector<std::string> args = {self, "--test-case=openni virtual camera (child):*"};
  std::vector<std::string> env = {std::string(kChildEnv) + "=" + dir.string(),
                                  "LD_LIBRARY_PATH=" + layout.string()};
  for (char** e = environ; *e; ++e)
    if (std::strncmp(*e, "LD_LIBRARY_PATH=", 16) != 0 &&
        std::strncmp(*e, kChildEnv, std::strlen(kChildEnv)) != 0)
      env.emplace_back(*e);
  std::vector<char*> argv, envp;
  for (auto& a : args) argv.push_back(a.data());
  for (auto& e : env) envp.push_back(e.data());
  argv.push_back(nullptr), envp.push_back(nullptr);

  const std::string log = (dir / "child.log").string();
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, self.c_str(), &fa, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&fa);
  REQUIRE_MESSAGE(rc == 0, "posix_spawn " << self << ": " << std::strerror(rc));
  // A hung child (an OpenNI2 deadlock) must not hang the suite: it gets 5 minutes, not a timing.
  int status = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (test::seconds_since(t0) > 300) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      FAIL("the child process hung; its output is in " << log);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::stringstream out;
  out << std::ifstream(log).rdbuf();
  const std::string text = out.str();
  INFO("child output (" << log << "):\n" << text);
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  // Not vacuous: every child case ran and passed.
  // (No std::regex: GCC 12 warns inside it under -O1 -Werror.)
  const size_t at = text.rfind("test cases:");
  REQUIRE(at != std::string::npos);
  int ran = -1, passed = -1;
  REQUIRE(std::sscanf(text.c_str() + at, "test cases: %d | %d passed", &ran, &passed) == 2);
  CHECK(ran == 5);
  CHECK(passed == 5);
}

// ---- The child's cases: run only inside the child process set up above. ----

TEST_CASE("openni virtual camera (child): live capture by URI, as the first device and by serial" *
          doctest::skip(!in_child())) {
  CHECK(list_openni_devices().find(vc::kUri) != std::string::npos);
  for (const std::string& uri :
       {kCameraUri, std::string("openni://"), std::string("openni://") + vc::kSerial}) {
    CAPTURE(uri);
    SourceOptions opt;
    opt.width = 320, opt.height = 240;
    auto src = open_source(parse_source_uri(uri), opt);
    auto* ni = dynamic_cast<OpenNiSource*>(src.get());
    REQUIRE(ni);
    CHECK(ni->is_live());
    CHECK(ni->depth_mode() == "320x240@30 DEPTH_1_MM");
    CHECK(ni->color_mode() == "320x240@30 RGB888");
    CHECK(ni->registered());  // the device accepted depth-to-colour registration
    CHECK(ni->describe().find(std::string("serial ") + vc::kSerial) != std::string::npos);
    // Intrinsics from the field of view the device reports, not the Kinect fallback.
    const CameraIntrinsics k = ni->intrinsics();
    CHECK(k.fx == doctest::Approx(320 / (2 * std::tan(vc::kHfovDeg * M_PI / 360))).epsilon(1e-4));
    CHECK(k.fy == doctest::Approx(240 / (2 * std::tan(vc::kVfovDeg * M_PI / 360))).epsilon(1e-4));
    Frame f;
    uint32_t prev = 0;
    for (int i = 0; i < 5; ++i) {
      REQUIRE(next_frame(*src, f) == ReadStatus::Frame);
      const uint32_t n = live_stamp(f);
      // Newer each time; a live source skips frames when its consumer is slower than the camera
      // (this check of every pixel, under a sanitizer on a loaded machine), so not necessarily +1.
      if (i > 0) CHECK(n > prev);
      CHECK(f.timestamp_ns == int64_t(n) * int64_t(vc::kPeriodUs) * 1000);
      check_pattern(f, n, color_stamp(f), 320, 240);
      prev = n;
    }
  }
  // The default request (640x480@30) picks the camera's VGA modes.
  OpenNiSource vga(parse_source_uri(kCameraUri), SourceOptions{});
  CHECK(vga.depth_mode() == "640x480@30 DEPTH_1_MM");
  CHECK(vga.color_mode() == "640x480@30 RGB888");
  Frame f;
  REQUIRE(next_frame(vga, f) == ReadStatus::Frame);
  check_pattern(f, live_stamp(f), color_stamp(f), 640, 480);
}

TEST_CASE(
    "openni virtual camera (child): an .oni from OpenNI2's Recorder plays back every frame, as fast as read" *
    doctest::skip(!in_child())) {
  const std::string path = (child_dir() / "fast.oni").string();
  record(path, 30);
  {
    OpenNiSource probe(parse_source_uri(path), {});
    CHECK(probe.is_playback());
    CHECK(probe.depth_mode() == "320x240@30 DEPTH_1_MM");
    CHECK(probe.color_mode() == "320x240@30 RGB888");
    CHECK(probe.nominal_fps() == doctest::Approx(30));
    // The recording keeps the field of view, so the intrinsics are the camera's.
    CHECK(probe.intrinsics().fx ==
          doctest::Approx(320 / (2 * std::tan(vc::kHfovDeg * M_PI / 360))).epsilon(1e-4));
    // The Recorder stores every frame the driver delivered between its start and close: at least
    // the 30 we read (bar one or two that came before it started), more if reading skipped some.
    CHECK(probe.frame_count() >= 28);
  }

  SourceOptions fast;
  fast.paced = false;
  const Played p = play_and_check(path, fast);
  MESSAGE("fast playback: " << p.frames << " frames in " << p.wall_s << " s");
}

TEST_CASE("openni virtual camera (child): paced playback delivers the same frames at the recorded rate" *
          doctest::skip(!in_child())) {
  const std::string path = (child_dir() / "paced.oni").string();
  record(path, 20);
  SourceOptions paced;
  paced.paced = true;
  const Played p = play_and_check(path, paced);
  CHECK(p.frames >= 2);
  // A lower bound only, which no machine load can break: pacing spreads the frames over the
  // recorded time they span, instead of delivering them at once.
  CHECK(p.wall_s >= 0.8 * p.span_s);
  MESSAGE("paced playback: " << p.frames << " frames spanning " << p.span_s << " s in " << p.wall_s << " s");
}

TEST_CASE("openni virtual camera (child): looped playback starts again at the end" *
          doctest::skip(!in_child())) {
  const std::string path = (child_dir() / "loop.oni").string();
  record(path, 10);
  SourceOptions opt;
  opt.loop = true;
  OpenNiSource play(parse_source_uri(path), opt);
  const long n = play.frame_count();
  REQUIRE(n > 0);
  Frame f;
  std::vector<uint32_t> stamps;
  for (long i = 0; i < 2 * n + 3; ++i) {
    REQUIRE(next_frame(play, f) == ReadStatus::Frame);
    stamps.push_back(depth_stamp(f));
    CHECK(std::abs(int64_t(color_stamp(f)) - int64_t(stamps.back())) <= 1);  // see play_and_check
  }
  // Each pass is the whole recording in order, frame numbers starting over.
  for (long i = 0; i < 2 * n + 3; ++i) CHECK(stamps[size_t(i)] == stamps[0] + uint32_t(i % n));
}

TEST_CASE("openni virtual camera (child): an unplugged camera is reported, and ReconnectingSource resumes" *
          doctest::skip(!in_child())) {
  // The driver reports itself unplugged after 5 depth frames, and comes back when opened again.
  setenv("ACTIOND_VIRTUAL_CAMERA_UNPLUG_AFTER", "5", 1);
  SourceOptions opt;
  opt.width = 320, opt.height = 240;
  {
    OpenNiSource src(parse_source_uri(kCameraUri), opt);
    Frame f;
    int frames = 0;
    ReadStatus st;
    while ((st = next_frame(src, f)) == ReadStatus::Frame) ++frames;
    CHECK(st == ReadStatus::Error);
    CHECK(frames <= 5);
    CHECK(src.error() == kCameraUri + ": device disconnected (unplugged?)");
  }
  {
    ReconnectParams rp;
    rp.initial_backoff_s = 0.05;
    ReconnectingSource src(
        kCameraUri, [&] { return open_source(parse_source_uri(kCameraUri), opt); }, rp);
    // It may open before the camera is back from the unplug above (an error, then a retry);
    // then it gets unplugged after 5 frames too, and must come back from that.
    Frame f;
    int unplugs = 0, frames_after_unplug = 0;
    for (int i = 0; i < 1000 && frames_after_unplug < 3; ++i) {
      const ReadStatus st = src.next(f);
      if (st == ReadStatus::Frame) {
        if (unplugs > 0) ++frames_after_unplug;
        check_pattern(f, live_stamp(f), color_stamp(f), 320, 240);
      } else if (st == ReadStatus::Error && src.error().find("device disconnected") != std::string::npos) {
        ++unplugs;
      }
    }
    CHECK(unplugs >= 1);
    CHECK(frames_after_unplug >= 3);  // capture resumed on the reopened device
  }
  unsetenv("ACTIOND_VIRTUAL_CAMERA_UNPLUG_AFTER");
}
