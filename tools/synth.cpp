// actiond-synth: synthetic RGB-D recordings with exact ground truth (see include/actiond/sim/).
//   actiond-synth dataset --actions thesis6|globalcues|ias15|all --actors N --reps R --seed S --out DIR
//                         [--size 640x480|320x240] [--preview]
//   actiond-synth scene --people K --seconds T --seed S --out FILE.rgbd [--actions SET] [--size WxH] [--preview]
//                       [--falls RATE]   (falls per person and minute; --actions fallfree: a day without falls)
//   actiond-synth preview --input URI --out FILE.png [--columns N] [--width PX]
//     the same contact sheet for any source, real or synthetic, so the two can be set side by side
// Common: --ideal (a perfect sensor: no noise, shadows or dropouts).
#include "actiond/core/error.hpp"
#include "actiond/io/source_uri.hpp"
#include "actiond/sim/contact_sheet.hpp"
#include "actiond/sim/recording.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

const char* kUsage =
    "usage:\n"
    "  actiond-synth dataset --actions thesis6|globalcues|ias15|all|LABEL,... --actors N --reps R --seed S\n"
    "                        --out DIR [--size 640x480|320x240] [--preview] [--ideal]\n"
    "  actiond-synth scene --people K --seconds T --seed S --out FILE.rgbd [--actions SET]\n"
    "                      [--size 640x480|320x240] [--preview] [--ideal] [--no-flow-truth] [--in-view]\n"
    "                      [--falls RATE]  (falls per person and minute; sets: thesis6, globalcues, ias15, falls,\n"
    "                      fallfree = sitting, crouching, picking up, lying down on a sofa and no fall, all)\n"
    "  actiond-synth preview --input URI --out FILE.png [--columns N] [--width PX]\n";

struct Args {
  std::vector<std::string> v;
  size_t i = 0;
  std::string value(const std::string& flag) {
    if (i + 1 >= v.size()) throw actiond::InputError(flag + ": a value is expected");
    return v[++i];
  }
};

long to_long(const std::string& flag, const std::string& s) {
  char* end = nullptr;
  const long x = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end) throw actiond::InputError(flag + ": '" + s + "' is not an integer");
  return x;
}
double to_double(const std::string& flag, const std::string& s) {
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  if (s.empty() || *end) throw actiond::InputError(flag + ": '" + s + "' is not a number");
  return x;
}
void set_size(const std::string& s, int& w, int& h) {
  const auto k = actiond::sim::intrinsics_for_size(s);
  w = k.width, h = k.height;
}

// A contact sheet (rows: depth, colour, instance ids or person masks, true flow speed) of N frames
// spread evenly over any source; rows the source has no data for stay black.
int preview(Args& a) {
  std::string input, out;
  int columns = 8, width = 160;
  for (; a.i < a.v.size(); ++a.i) {
    const std::string f = a.v[a.i];
    if (f == "--input") input = a.value(f);
    else if (f == "--out") out = a.value(f);
    else if (f == "--columns") columns = int(to_long(f, a.value(f)));
    else if (f == "--width") width = int(to_long(f, a.value(f)));
    else throw actiond::InputError("preview: unknown option '" + f + "'\n" + kUsage);
  }
  if (input.empty() || out.empty()) throw actiond::InputError(std::string("preview: --input and --out are required\n") + kUsage);
  if (columns < 1 || columns > 64 || width < 16 || width > 1280)
    throw actiond::InputError("preview: --columns 1..64 and --width 16..1280 expected");
  auto source = actiond::io::open_source(actiond::io::parse_source_uri(input), {});
  const long n = source->frame_count();
  if (n <= 0) throw actiond::InputError("preview: " + input + ": the number of frames is not known (a live source?)");
  const auto k = source->intrinsics();
  actiond::sim::ContactSheet sheet(columns, width, std::max(1, width * k.height / std::max(1, k.width)));
  actiond::Frame frame;
  actiond::sim::PreviewPicker pick(n, columns);
  for (uint64_t i = 0; sheet.filled() < columns; ++i) {
    const auto st = source->next(frame);
    if (st == actiond::io::ReadStatus::End) break;
    if (st != actiond::io::ReadStatus::Frame) throw actiond::InputError("preview: " + source->error());
    if (pick.want(i)) sheet.add(frame);
  }
  sheet.write(out);
  std::printf("%s: %d frames of %s\n", out.c_str(), sheet.filled(), source->describe().c_str());
  return 0;
}

int run(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string cmd = argv[1];
  Args a{std::vector<std::string>(argv + 2, argv + argc)};
  if (cmd == "preview") return preview(a);
  const auto t0 = std::chrono::steady_clock::now();
  actiond::sim::WriteSummary sum;
  if (cmd == "dataset") {
    actiond::sim::DatasetOptions o;
    for (; a.i < a.v.size(); ++a.i) {
      const std::string f = a.v[a.i];
      if (f == "--actions") o.actions = a.value(f);
      else if (f == "--actors") o.actors = int(to_long(f, a.value(f)));
      else if (f == "--reps") o.reps = int(to_long(f, a.value(f)));
      else if (f == "--seed") o.seed = uint64_t(to_long(f, a.value(f)));
      else if (f == "--out") o.out = a.value(f);
      else if (f == "--size") set_size(a.value(f), o.width, o.height);
      else if (f == "--preview") o.preview = true;
      else if (f == "--ideal") o.sensor = actiond::sim::SensorParams::ideal();
      else throw actiond::InputError("dataset: unknown option '" + f + "'\n" + kUsage);
    }
    sum = actiond::sim::write_dataset(o);
    std::printf("%s: %zu clips, %zu frames (%zu dropped by the sensor model)", o.out.c_str(), sum.clips, sum.frames,
                sum.dropped);
  } else if (cmd == "scene") {
    actiond::sim::SceneOptions o;
    for (; a.i < a.v.size(); ++a.i) {
      const std::string f = a.v[a.i];
      if (f == "--people") o.people = int(to_long(f, a.value(f)));
      else if (f == "--seconds") o.seconds = to_double(f, a.value(f));
      else if (f == "--seed") o.seed = uint64_t(to_long(f, a.value(f)));
      else if (f == "--out") o.out = a.value(f);
      else if (f == "--actions") o.actions = a.value(f);
      else if (f == "--size") set_size(a.value(f), o.width, o.height);
      else if (f == "--preview") o.preview = true;
      else if (f == "--ideal") o.sensor = actiond::sim::SensorParams::ideal();
      else if (f == "--no-flow-truth") o.flow_truth = false;
      else if (f == "--in-view") o.in_view = true;
      else if (f == "--falls") o.falls_per_min = to_double(f, a.value(f));
      else throw actiond::InputError("scene: unknown option '" + f + "'\n" + kUsage);
    }
    sum = actiond::sim::write_scene(o);
    std::printf("%s: %zu frames (%zu dropped by the sensor model)", o.out.c_str(), sum.frames, sum.dropped);
  } else {
    std::fprintf(stderr, "actiond-synth: unknown command '%s'\n%s", cmd.c_str(), kUsage);
    return 2;
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(" in %.1f s\n", s);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "actiond-synth: %s\n", e.what());
    return 1;
  }
}
