// actiond-record: records any source to our .rgbd container, or an OpenNI2 source to .oni.
//   actiond-record --input URI --out FILE.rgbd|FILE.oni [--frames N] [--seconds S]
//                  [--width W --height H --fps F] [--paced]
// SIGINT/SIGTERM stop the recording cleanly: the file is closed (the .rgbd index, the .oni seek
// tables are written on close), so an interrupted recording is complete up to its last frame.
#include "actiond/core/clock.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/io/oni_recorder.hpp"
#include "actiond/io/openni_source.hpp"
#include "actiond/io/reconnecting_source.hpp"
#include "actiond/io/rgbd_file.hpp"
#include "actiond/io/source_uri.hpp"
#include "common/cli.hpp"

#include <nlohmann/json.hpp>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>

// Leaks inside OpenNI2 and its drivers are not ours (see tests/io/test_openni.cpp).
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libOpenNI2.so\nleak:libDummyDevice.so\nleak:libOniFile.so\nleak:libPS1080.so\nleak:libPSLink.so\n";
}

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }  // next() returns within about a frame period

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace actiond;
  std::string input, out;
  long max_frames = -1;
  double max_seconds = -1;
  io::SourceOptions opt;
  CLI::App app{"Records any source to our .rgbd container, or an OpenNI2 source to .oni.\n"
               "URI: openni://, openni://SERIAL, openni://Dummy, FILE.oni, FILE.rgbd, tum:DIR, seq:DIR, ...",
               "actiond-record"};
  app.add_option("--input", input, "the source URI")->required();
  app.add_option("--out", out, "FILE.rgbd, or FILE.oni (an OpenNI2 source only)")
      ->required()
      ->check([](const std::string& s) {
        return ends_with(s, ".rgbd") || ends_with(s, ".oni") ? "" : "must end in .rgbd or .oni";
      });
  app.add_option("--frames", max_frames, "stop after N frames")->check(tools::at_least(0L));
  app.add_option("--seconds", max_seconds, "stop after S seconds")->check(tools::at_least(0.0));
  app.add_option("--width", opt.width, "camera mode width")->check(tools::at_least(1));
  app.add_option("--height", opt.height, "camera mode height")->check(tools::at_least(1));
  app.add_option("--fps", opt.fps, "camera mode frame rate")->check(tools::at_least(1));
  app.add_flag("--paced", opt.paced, "play a recording at its own rate");
  if (auto code = tools::parse_args(app, argc, argv)) return *code;
  const bool to_oni = ends_with(out, ".oni");

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  auto log = log::get("record");
  try {
    const io::SourceUri uri = io::parse_source_uri(input);
    const bool openni = uri.scheme == "openni" || uri.scheme == "oni";
    std::unique_ptr<io::FrameSource> source;
    std::unique_ptr<io::OniRecorder> oni;
    if (to_oni) {
      if (!openni) throw InputError(out + ": .oni output needs an OpenNI2 source (openni:// or FILE.oni), not " + input);
      // OpenNI2's Recorder is attached to one device's streams, so no reconnecting here.
      auto ni = std::make_unique<io::OpenNiSource>(uri, opt);
      if (uri.scheme == "openni" && uri.target == "Dummy")
        log->warn("{}: OpenNI2 2.2 plays no frame of a recording of its Dummy device (Dummy reports no cropping "
                  "property, which the player needs); the file is still written", out);
      oni = std::make_unique<io::OniRecorder>(*ni, out);
      source = std::move(ni);
    } else if (uri.scheme == "openni") {
      io::ReconnectParams rp;
      rp.stall_timeout_s = opt.stall_timeout_s;
      source = std::make_unique<io::ReconnectingSource>(
          input, [uri, opt] { return io::open_source(uri, opt); }, rp);
    } else {
      source = io::open_source(uri, opt);
    }
    log->info("recording {} to {}", source->describe(), out);

    std::optional<io::RgbdWriter> rgbd;
    Frame frame;
    long frames = 0;
    const int64_t t0 = monotonic_ns();
    while (!g_stop) {
      if (max_frames >= 0 && frames >= max_frames) break;
      if (max_seconds >= 0 && (monotonic_ns() - t0) * 1e-9 >= max_seconds) break;
      const io::ReadStatus st = source->next(frame);
      if (st == io::ReadStatus::End) break;
      if (st == io::ReadStatus::Timeout) continue;
      if (st == io::ReadStatus::Error) {
        if (source->is_live() && !to_oni) continue;  // the reconnecting source reports and reopens
        throw InputError(source->error());
      }
      if (!to_oni) {
        if (!rgbd) {  // the header is taken from the first frame (sizes, depth unit, streams present)
          io::RgbdHeader h;
          h.intrinsics = source->intrinsics();
          const int w = !frame.depth.empty() ? frame.depth.width : frame.color.width;
          const int hgt = !frame.depth.empty() ? frame.depth.height : frame.color.height;
          if (h.intrinsics.width != w || h.intrinsics.height != hgt) h.intrinsics = h.intrinsics.scaled(w, hgt);
          h.depth_unit_m = frame.depth.unit_m;
          h.has_depth = !frame.depth.empty();
          h.has_color = !frame.color.empty();
          h.fps = source->nominal_fps();
          h.metadata_json = nlohmann::json{{"recorded_by", "actiond-record"}, {"source", input}}.dump();
          rgbd.emplace(out, h);
        }
        rgbd->write(frame);
      }
      ++frames;
    }
    if (rgbd) rgbd->close();
    if (oni) oni->close();
    const double secs = (monotonic_ns() - t0) * 1e-9;
    std::printf("%s: %ld frames in %.1f s%s\n", out.c_str(), frames, secs, g_stop ? " (stopped by signal)" : "");
    if (!to_oni && !rgbd) {
      std::fprintf(stderr, "actiond-record: %s gave no frame; %s not written\n", input.c_str(), out.c_str());
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "actiond-record: %s\n", e.what());
    return 1;
  }
}
