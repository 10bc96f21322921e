// actiond-bench pipeline: the whole per-frame path of the daemon (perception -> tracking -> flow
// -> recognition -> events, app::Pipeline) on standard inputs, on one core.
//   actiond-bench pipeline [--people 1,3,6] [--seconds 10] [--warmup 1] [--cases synth,roam,pcd-desk,person-turning]
//                          [--config FILE.toml] [--model FILE] [--data DIR] [--json FILE] [--svg FILE]
// Inputs:
//   synth-K    a synthetic VGA scene with K people, all of them wholly in view all the time
//              (actiond-synth scene --in-view, seed 1, thesis6 actions, Kinect sensor model),
//              rendered once into a cache directory ($TMPDIR/actiond-bench-pipeline);
//   roam-K     the same without --in-view: people also walk out of the image (as in the demo);
//   pcd-desk   the three real Kinect frames of ../shared/data/pcd-desk, looped (no person);
//   person-turning  the real 100-frame sequence, people from its masks (no floor in view).
// The first --warmup seconds of frames run untimed and uncounted; a warm-up as long as the scene
// (--warmup 11 for the 11 s scenes of --seconds 10) makes the measured frames the same scene a
// second time, when every buffer and pool has reached the scene's high-water mark: the steady
// state of issue #9. Frames are read from the file between timed calls (a short source is looped), so reading
// costs nothing here and only one frame is held. Per stage: median and 99th percentile of the
// wall time per frame (StageTimes of the pipeline); for the whole frame also the thread's CPU
// time; frames/s = frames / summed wall time (one core: the pipeline is one thread); points per
// person = the flow cloud's size; allocations per frame = operator new / malloc calls inside
// Pipeline::process (alloc_counter.hpp), in total and per stage (perception, tracking, flow,
// recognition: Pipeline's StageCounts; the total also has the wiring between stages and the
// events); peak memory = VmHWM of this process during each case
// (reset before it through /proc/self/clear_refs).
// The first second of each case is a warm-up and not counted (buffers and trees grow there).
// --svg FILE draws the per-stage median cost against the number of people (synth-1..6).
#include "bench/alloc_counter.hpp"
#include "bench/bench_util.hpp"
#include "bench/svg_plot.hpp"
#include "common/subcommands.hpp"

#include "actiond/app/config.hpp"
#include "actiond/app/model_locator.hpp"
#include "actiond/app/pipeline.hpp"
#include "actiond/core/error.hpp"
#include "actiond/flow/flow_cloud.hpp"
#include "actiond/io/source_uri.hpp"
#include "actiond/recognition/action_model.hpp"
#include "actiond/sim/recording.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace {

using namespace actiond::bench;

using namespace actiond;
namespace fs = std::filesystem;


struct Case {
  std::string name, uri;
  bool masks = false;
  int frames = 0;  // frames to run (a source shorter than this is looped)
};

struct Result {
  std::string name;
  int frames = 0;
  double people = 0, points_per_person = 0, allocs_per_frame = 0;
  app::StageCounts allocs;  // summed over the counted frames
  long peak_kb = 0;
  std::vector<double> perception, tracking, flow, recognition, total, cpu;
};

// A synthetic scene rendered once and kept between runs (same options, same bytes).
std::string synth_scene(int people, double seconds, bool in_view) {
  const char* tmp = std::getenv("TMPDIR");
  const fs::path dir = fs::path(tmp && *tmp ? tmp : "/tmp") / "actiond-bench-pipeline";
  fs::create_directories(dir);
  std::ostringstream name;
  name << "scene_p" << people << "_s" << seconds << (in_view ? "_inview" : "") << "_seed1.rgbd";
  const fs::path path = dir / name.str();
  if (!fs::exists(path)) {
    std::fprintf(stderr, "rendering %s ...\n", path.c_str());
    sim::SceneOptions o;
    o.people = people, o.seconds = seconds, o.seed = 1, o.out = (dir / ("tmp_" + name.str())).string();
    o.flow_truth = false;  // the pipeline does not read it
    o.in_view = in_view;
    sim::write_scene(o);
    fs::rename(o.out, path);
  }
  return path.string();
}

Result run_case(const Case& c, const app::Config& config,
                const std::shared_ptr<const recognition::ActionModel>& model, double warmup_s) {
  // Reset this process's peak RSS (Linux >= 4.0), so VmHWM is the peak of this case alone and not
  // of the scene rendering or an earlier case.
  std::ofstream("/proc/self/clear_refs") << "5";
  const io::SourceUri uri = io::parse_source_uri(c.uri);
  auto source = io::open_source(uri, {});
  const double fps = source->nominal_fps() > 0 ? source->nominal_fps() : 30.0;
  app::PipelineOptions po;
  po.use_masks = c.masks;
  // The pipeline reads the live counter at its stage boundaries (allocations per stage).
  const AllocCount* live = nullptr;
  po.probe = [&live] { return live ? live->count() : 0L; };
  app::Pipeline pipeline(config, source->intrinsics(), model, 0.0, po);
  Result r;
  r.name = c.name;
  const int warmup = int(warmup_s * fps);
  double people = 0, points = 0, with_flow = 0;
  long allocations = 0;
  int read = 0;
  Frame f;
  for (int i = 0; i < c.frames + warmup; ++i) {
    io::ReadStatus st = source->next(f);
    if (st == io::ReadStatus::End && read > 0) {  // loop a short source
      source = io::open_source(uri, {});
      st = source->next(f);
    }
    if (st != io::ReadStatus::Frame) throw InputError(c.name + ": " + (read ? source->error() : "no frame in " + c.uri));
    ++read;
    // Looped sources keep a steady clock: frame i is at i / fps whatever the file says.
    f.index = uint64_t(i);
    f.timestamp_ns = int64_t(double(i) / fps * 1e9);
    const double c0 = thread_cpu_s();
    long allocs = 0;
    {
      AllocCount count;
      live = &count;
      pipeline.process(f);
      allocs = count.count();
      live = nullptr;
    }
    const double cpu = thread_cpu_s() - c0;
    if (i < warmup) continue;
    const auto& t = pipeline.times();
    r.perception.push_back(t.perception), r.tracking.push_back(t.tracking), r.flow.push_back(t.flow);
    r.recognition.push_back(t.recognition), r.total.push_back(t.total), r.cpu.push_back(cpu);
    allocations += allocs;
    const app::StageCounts& sc = pipeline.counts();
    r.allocs.perception += sc.perception, r.allocs.tracking += sc.tracking, r.allocs.flow += sc.flow;
    r.allocs.recognition += sc.recognition, r.allocs.total += sc.total;
    people += double(pipeline.people().size());
    for (const auto& p : pipeline.people())
      if (const flow::FlowCloud* fc = pipeline.flow_of(p.track)) points += double(fc->size()), ++with_flow;
  }
  r.frames = c.frames;
  r.people = people / c.frames;
  r.points_per_person = with_flow > 0 ? points / with_flow : 0;
  r.allocs_per_frame = double(allocations) / c.frames;
  r.peak_kb = vm_hwm_kb();
  return r;
}

struct PipelineArgs {
  std::vector<int> people{1, 3, 6};
  double seconds = 10, warmup = 1;
  std::string cases = "synth,roam,pcd-desk,person-turning", json_path, svg_path, config_path, model_path, data_dir;
};

int bench_pipeline(const PipelineArgs& a) {
  const std::vector<int>& people = a.people;
  const double seconds = a.seconds, warmup = a.warmup;
  const std::string &cases = a.cases, &json_path = a.json_path, &svg_path = a.svg_path,
                    &config_path = a.config_path, &model_path = a.model_path;
  std::string data_dir = a.data_dir;
  app::Config config;
  if (!config_path.empty()) config = app::load_config(config_path);
  // As the daemon: --model, else the config's `model`, else the shipped default; refused when it
  // does not fit the config or is not found (`--model none`: the global cues only).
  if (!model_path.empty()) config.general.model = model_path;
  const app::LocatedModel located = app::load_located_model(config.general.model, config.recognition);
  const auto& model = located.model;
  std::printf("whole pipeline per frame, one thread (Release build expected); model: %s\n",
              located.model ? located.path.c_str() : "none (global cues only)");

  const int n = int(seconds * 30);
  std::vector<Case> list;
  auto want = [&](const std::string& k) {
    return ("," + cases + ",").find("," + k + ",") != std::string::npos;
  };
  if (want("synth"))
    for (int k : people)
      list.push_back({"synth-" + std::to_string(k), synth_scene(k, seconds + 1, true), false, n});
  if (want("roam"))
    for (int k : people)
      list.push_back({"roam-" + std::to_string(k), synth_scene(k, seconds + 1, false), false, n});
  if (data_dir.empty()) data_dir = find_shared_data();
  const fs::path data = data_dir.empty() ? fs::path("../shared/data") : fs::path(data_dir);
  if (want("pcd-desk")) {
    if (fs::exists(data / "pcd-desk"))
      list.push_back({"pcd-desk", (data / "pcd-desk").string(), false, n});
    else
      std::printf("pcd-desk: %s not found: skipped\n", (data / "pcd-desk").c_str());
  }
  if (want("person-turning")) {
    if (fs::exists(data / "kinect-person-turning"))
      list.push_back({"person-turning", "seq:" + (data / "kinect-person-turning").string(), true, 100});
    else
      std::printf("person-turning: %s not found: skipped\n", (data / "kinect-person-turning").c_str());
  }

  nlohmann::json out;
  out["cases"] = nlohmann::json::array();
  std::printf("%-15s %6s %6s %6s | %-13s %-13s %-13s %-13s | %-13s %7s %7s | %s\n", "case", "frames", "people",
              "pts/p", "perception", "tracking", "flow", "recognition", "total ms", "fps", "VmHWM",
              "allocations / frame");
  std::printf("%-15s %6s %6s %6s | %-13s %-13s %-13s %-13s | %-13s %7s %7s | %6s %6s %6s %6s %6s\n", "", "", "", "",
              "med / p99", "med / p99", "med / p99", "med / p99", "med / p99", "", "MB", "perc", "track", "flow",
              "recog", "total");
  std::vector<PlotSeries> plot{{"perception", {}}, {"tracking", {}}, {"flow", {}}, {"recognition", {}}, {"total", {}}};
  for (const Case& c : list) {
    const Result r = run_case(c, config, model, warmup);
    double sum = 0;
    for (double t : r.total) sum += t;
    const double fps = sum > 0 ? double(r.total.size()) / sum : 0;
    auto ms = [](const std::vector<double>& v, double q) { return 1e3 * percentile(v, q); };
    auto per_frame = [&](long n) { return r.frames > 0 ? double(n) / r.frames : 0.0; };
    std::printf(
        "%-15s %6d %6.2f %6.0f | %5.2f / %5.2f %5.2f / %5.2f %5.2f / %5.2f %5.2f / %5.2f | %5.2f / %5.2f "
        "%7.1f %7.0f | %6.2f %6.2f %6.2f %6.2f %6.2f\n",
        r.name.c_str(), r.frames, r.people, r.points_per_person, ms(r.perception, .5), ms(r.perception, .99),
        ms(r.tracking, .5), ms(r.tracking, .99), ms(r.flow, .5), ms(r.flow, .99), ms(r.recognition, .5),
        ms(r.recognition, .99), ms(r.total, .5), ms(r.total, .99), fps, double(r.peak_kb) / 1024.0,
        per_frame(r.allocs.perception), per_frame(r.allocs.tracking), per_frame(r.allocs.flow),
        per_frame(r.allocs.recognition), r.allocs_per_frame);
    nlohmann::json j;
    j["case"] = r.name, j["frames"] = r.frames, j["people"] = r.people,
    j["points_per_person"] = r.points_per_person;
    j["fps"] = fps;
    j["allocs_per_frame"] = r.allocs_per_frame, j["peak_memory_kb"] = r.peak_kb;
    // Per stage; "other" = the rest of Pipeline::process (wiring, reports, events).
    j["allocs_per_frame_by_stage"] = {
        {"perception", per_frame(r.allocs.perception)},
        {"tracking", per_frame(r.allocs.tracking)},
        {"flow", per_frame(r.allocs.flow)},
        {"recognition", per_frame(r.allocs.recognition)},
        {"other", per_frame(r.allocs.total - r.allocs.perception - r.allocs.tracking - r.allocs.flow -
                            r.allocs.recognition)}};
    for (auto [key, v] : {std::pair{"perception", &r.perception},
                          {"tracking", &r.tracking},
                          {"flow", &r.flow},
                          {"recognition", &r.recognition},
                          {"total", &r.total},
                          {"cpu", &r.cpu}})
      j["stages_ms"][key] = {{"median", ms(*v, .5)}, {"p99", ms(*v, .99)}};
    out["cases"].push_back(j);
    if (r.name == "synth-3") out["fps"] = fps;  // the headline figure of issue #9
    if (r.name.rfind("synth-", 0) == 0) {
      const std::vector<double>* v[] = {&r.perception, &r.tracking, &r.flow, &r.recognition, &r.total};
      for (size_t s = 0; s < plot.size(); ++s) plot[s].points.push_back({r.people, ms(*v[s], .5)});
    }
    std::fflush(stdout);
  }
  std::printf("VmHWM: peak resident memory of this process during each case (one frame held at a time); allocations: "
              "operator new%s inside Pipeline::process, per stage and in total (total - stages = wiring, reports, events)\n",
              alloc_counter_counts_malloc() ? " and malloc" : " (malloc not counted under ASan)");
  out["counts_malloc"] = alloc_counter_counts_malloc();
  if (!svg_path.empty()) {
    PlotOptions po;
    po.title = "actiond pipeline per VGA frame, one core (median wall ms), people wholly in view";
    po.x_label = "people in view (mean over the frames of synth-1 .. synth-K)";
    po.y_label = "ms per frame";
    write_svg_plot(svg_path, plot, po);
    std::printf("-> %s\n", svg_path.c_str());
  }
  if (!json_path.empty()) {
    std::ofstream(json_path) << out.dump(2) << "\n";
    std::printf("-> %s\n", json_path.c_str());
  }
  return 0;
}

void add_pipeline_options(CLI::App& sub, PipelineArgs& a) {
  sub.add_option("--people", a.people,
                 "LIST of 1..12: the synthetic scenes' numbers of people (default 1,3,6)")
      ->delimiter(',')
      ->check(CLI::Range(1, 12));
  sub.add_option("--seconds", a.seconds, "measured seconds per case, 1..600 (default 10)")
      ->check(CLI::Range(1.0, 600.0));
  sub.add_option("--warmup", a.warmup, "untimed seconds first, 0..600 (default 1)")
      ->check(CLI::Range(0.0, 600.0));
  sub.add_option("--cases", a.cases, "LIST of synth, roam, pcd-desk, person-turning (default all)");
  sub.add_option("--config", a.config_path, "FILE.toml (default: the built-in defaults)");
  sub.add_option("--model", a.model_path,
                 "the model (default: the config's, as the daemon locates it; none: the "
                 "global cues only)");
  sub.add_option("--data", a.data_dir, "the real data sets (default: ../shared/data or $ACTIOND_DATA)");
  sub.add_option("--json", a.json_path, "also write the figures as JSON");
  sub.add_option("--svg", a.svg_path, "also plot the per-stage cost against the number of people");
}

const actiond::tools::Register reg(
    "pipeline", "the whole pipeline per frame on synthetic 1/3/6-person VGA scenes and real data",
    actiond::tools::options_then(add_pipeline_options, bench_pipeline));

}  // namespace
