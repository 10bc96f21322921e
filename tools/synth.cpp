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
#include "common/cli.hpp"

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

namespace {

using actiond::tools::at_least;

// --size: one of the sizes the sensor model knows (intrinsics_for_size says which).
void add_size_option(CLI::App& sub, int& width, int& height) {
  sub.add_option_function<std::string>(
         "--size",
         [&width, &height](const std::string& s) {
           const auto k = actiond::sim::intrinsics_for_size(s);
           width = k.width, height = k.height;
         },
         "frame size (default 640x480)")
      ->check(CLI::IsMember({"640x480", "320x240"}));
}

void add_dataset_options(CLI::App& sub, actiond::sim::DatasetOptions& o) {
  sub.add_option("--actions", o.actions, "thesis6|globalcues|ias15|all|LABEL,... (default thesis6)");
  sub.add_option("--actors", o.actors, "actors, each in a room of their own (default 6)")
      ->check(CLI::Range(1, 999));
  sub.add_option("--reps", o.reps, "repetitions of each action per actor (default 1)")
      ->check(CLI::Range(1, 100));
  sub.add_option("--seed", o.seed, "random seed (default 1)");
  sub.add_option("--out", o.out, "folder for the .rgbd clips and manifest.json")->required();
  add_size_option(sub, o.width, o.height);
  sub.add_flag("--preview", o.preview, "also write contact-sheet previews");
  sub.add_flag_callback(
      "--ideal", [&o] { o.sensor = actiond::sim::SensorParams::ideal(); },
      "a perfect sensor: no noise, shadows or dropouts");
}

void add_scene_options(CLI::App& sub, actiond::sim::SceneOptions& o) {
  sub.add_option("--people", o.people, "people in the room (default 3)")->check(CLI::Range(0, 64));
  sub.add_option("--seconds", o.seconds, "length of the recording, in (0, 3600] (default 20)")
      ->check(at_least(0.0));
  sub.add_option("--seed", o.seed, "random seed (default 1)");
  sub.add_option("--out", o.out, "the FILE.rgbd to write")->required();
  sub.add_option(
      "--actions", o.actions,
      "thesis6, globalcues, ias15, falls, fallfree (sitting, crouching, picking up, lying down on a "
      "sofa and no fall), all, or LABEL,... (default thesis6)");
  add_size_option(sub, o.width, o.height);
  sub.add_flag("--preview", o.preview, "also write a contact-sheet preview");
  sub.add_flag_callback(
      "--ideal", [&o] { o.sensor = actiond::sim::SensorParams::ideal(); },
      "a perfect sensor: no noise, shadows or dropouts");
  sub.add_flag_callback(
      "--no-flow-truth", [&o] { o.flow_truth = false; }, "no per-pixel scene-flow truth (most of the file)");
  sub.add_flag("--in-view", o.in_view, "keep every person wholly in the image");
  sub.add_option("--falls", o.falls_per_min, "falls per person and minute (default 0)")->check(at_least(0.0));
}

struct PreviewArgs {
  std::string input, out;
  int columns = 8, width = 160;
};

void add_preview_options(CLI::App& sub, PreviewArgs& o) {
  sub.add_option("--input", o.input, "any source URI, real or synthetic")->required();
  sub.add_option("--out", o.out, "the FILE.png to write")->required();
  sub.add_option("--columns", o.columns, "frames on the sheet (default 8)")->check(CLI::Range(1, 64));
  sub.add_option("--width", o.width, "width of one frame, pixels (default 160)")->check(CLI::Range(16, 1280));
}

// A contact sheet (rows: depth, colour, instance ids or person masks, true flow speed) of N frames
// spread evenly over any source; rows the source has no data for stay black.
int preview(const PreviewArgs& o) {
  const std::string &input = o.input, &out = o.out;
  const int columns = o.columns, width = o.width;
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

// The summary line of dataset and scene ends with the time it took.
int write_recordings(const actiond::sim::DatasetOptions* dataset, const actiond::sim::SceneOptions* scene) {
  const auto t0 = std::chrono::steady_clock::now();
  if (dataset) {
    const actiond::sim::WriteSummary sum = actiond::sim::write_dataset(*dataset);
    std::printf("%s: %zu clips, %zu frames (%zu dropped by the sensor model)", dataset->out.c_str(),
                sum.clips, sum.frames, sum.dropped);
  } else {
    const actiond::sim::WriteSummary sum = actiond::sim::write_scene(*scene);
    std::printf("%s: %zu frames (%zu dropped by the sensor model)", scene->out.c_str(), sum.frames,
                sum.dropped);
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(" in %.1f s\n", s);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Synthetic RGB-D recordings with exact ground truth (see include/actiond/sim/).",
               "actiond-synth"};
  app.require_subcommand(1);
  actiond::sim::DatasetOptions dataset;
  actiond::sim::SceneOptions scene;
  PreviewArgs sheet;
  CLI::App* ds =
      app.add_subcommand("dataset", "a folder of labelled clips (one action each) and manifest.json");
  add_dataset_options(*ds, dataset);
  CLI::App* sc = app.add_subcommand("scene", "one continuous recording of people acting in a room");
  add_scene_options(*sc, scene);
  CLI::App* pv = app.add_subcommand(
      "preview", "a contact sheet for any source, real or synthetic, so the two can be set side by side");
  add_preview_options(*pv, sheet);
  if (auto code = actiond::tools::parse_args(app, argc, argv)) return *code;
  try {
    if (pv->parsed()) return preview(sheet);
    return write_recordings(ds->parsed() ? &dataset : nullptr, &scene);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "actiond-synth: %s\n", e.what());
    return 1;
  }
}
