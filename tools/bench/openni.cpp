// actiond-bench openni: frames/s of OpenNI2 capture (the Dummy device by default, or any OpenNI2
// camera; drivers pace themselves at ~30 fps, so the CPU cost per frame is the figure that says
// how much a core can take) and of .oni playback as fast as possible (manual-trigger mode, looped
// for --seconds so that a short file still gives a steady figure).
//   actiond-bench openni [--seconds S] [--camera URI] [--width W --height H] [--oni FILE] [--json FILE]
// Without --oni the camera is recorded for up to 2 s with OpenNI2's Recorder and that file is
// played. OpenNI2 2.2 plays no frame of a Dummy recording (no cropping property), which is reported
// instead of a figure; record the test-only virtual camera instead (README, OpenNI2 section):
//   LD_LIBRARY_PATH=<layout> actiond-bench openni --camera openni://actiond-virtual-camera
#include "actiond/io/oni_recorder.hpp"
#include "actiond/io/openni_source.hpp"
#include "common/subcommands.hpp"

#include <nlohmann/json.hpp>

#include <time.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace actiond;
using namespace actiond::io;

double clock_s(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct Run {
  long frames = 0;
  double wall_s = 0, thread_cpu_s = 0, process_cpu_s = 0;
  std::string error;
};

// Reads frames for `seconds` (or to the end of a file) and times it.
Run capture(FrameSource& src, double seconds) {
  Run r;
  Frame f;
  const double w0 = clock_s(CLOCK_MONOTONIC), t0 = clock_s(CLOCK_THREAD_CPUTIME_ID),
               p0 = clock_s(CLOCK_PROCESS_CPUTIME_ID);
  while (clock_s(CLOCK_MONOTONIC) - w0 < seconds) {
    const ReadStatus st = src.next(f);
    if (st == ReadStatus::Frame) ++r.frames;
    if (st == ReadStatus::End) break;
    if (st == ReadStatus::Error) {
      r.error = src.error();
      break;
    }
  }
  r.wall_s = clock_s(CLOCK_MONOTONIC) - w0;
  r.thread_cpu_s = clock_s(CLOCK_THREAD_CPUTIME_ID) - t0;
  r.process_cpu_s = clock_s(CLOCK_PROCESS_CPUTIME_ID) - p0;
  return r;
}

nlohmann::json report(const char* what, const Run& r) {
  nlohmann::json j = {{"frames", r.frames}, {"wall_s", r.wall_s}};
  if (r.frames > 0) {
    j["fps_wall"] = r.frames / r.wall_s;
    j["ms_thread_cpu_per_frame"] = 1e3 * r.thread_cpu_s / r.frames;
    j["ms_process_cpu_per_frame"] = 1e3 * r.process_cpu_s / r.frames;
    j["fps_one_core_process_cpu"] = r.process_cpu_s > 0 ? r.frames / r.process_cpu_s : 0.0;
    std::printf("%-22s %6ld frames in %5.2f s: %6.1f frames/s wall; CPU per frame %.3f ms (reader thread), "
                "%.3f ms (process incl. OpenNI threads) = %.0f frames/s on one core\n",
                what, r.frames, r.wall_s, r.frames / r.wall_s, 1e3 * r.thread_cpu_s / r.frames,
                1e3 * r.process_cpu_s / r.frames, r.process_cpu_s > 0 ? r.frames / r.process_cpu_s : 0.0);
  } else {
    std::printf("%-22s no frames: %s\n", what, r.error.c_str());
  }
  if (!r.error.empty()) j["error"] = r.error;
  return j;
}

struct OpenNiArgs {
  double seconds = 3.0;
  std::string oni, json_path, camera = "openni://Dummy";
  SourceOptions live;
};

int bench_openni(const OpenNiArgs& a) {
  const double seconds = a.seconds;
  const std::string &oni = a.oni, &json_path = a.json_path, &camera = a.camera;
  const SourceOptions& live = a.live;
  nlohmann::json out;
  const std::string made = (std::filesystem::temp_directory_path() / "actiond-bench-openni.oni").string();
  {
    OpenNiSource cam(parse_source_uri(camera), live);
    out["capture"] = report("capture", capture(cam, seconds));
    out["capture"]["camera"] = camera;
    out["capture"]["mode"] = cam.depth_mode() + " + " + cam.color_mode();
    if (oni.empty()) {
      OniRecorder rec(cam, made);
      out["capture_recording"] = report("capture+record", capture(cam, std::min(seconds, 2.0)));
      rec.close();
    }
  }
  const std::string file = oni.empty() ? made : oni;
  SourceOptions opt;
  opt.paced = false;
  opt.loop = true;
  OpenNiSource play(parse_source_uri(file), opt);
  out["oni_playback"] = report(".oni playback (fast)", capture(play, seconds));
  out["oni_playback"]["file"] = file;
  out["oni_playback"]["frames_in_file"] = play.frame_count();
  out["oni_playback"]["mode"] = play.depth_mode() + " + " + play.color_mode();
  if (!json_path.empty()) std::ofstream(json_path) << out.dump(2) << "\n";
  return 0;
}

void add_openni_options(CLI::App& sub, OpenNiArgs& a) {
  sub.add_option("--seconds", a.seconds, "seconds per measurement (default 3)")->check(tools::at_least(0.0));
  sub.add_option("--camera", a.camera, "URI of the OpenNI2 camera (default openni://Dummy)");
  sub.add_option("--width", a.live.width, "camera mode width")->check(tools::at_least(1));
  sub.add_option("--height", a.live.height, "camera mode height")->check(tools::at_least(1));
  sub.add_option("--oni", a.oni, "FILE.oni to play (default: a recording of the camera)");
  sub.add_option("--json", a.json_path, "also write the figures as JSON");
}

actiond::tools::Register reg("openni", "OpenNI2 capture (Dummy or any camera) and .oni playback frames/s",
                             actiond::tools::options_then(add_openni_options, bench_openni));

}  // namespace
