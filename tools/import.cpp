// actiond-import: converts public data sets into our data-set layout (a folder of .rgbd clips plus
// manifest.json, the contract actiond-train and actiond-eval read). The reading is in the io
// library (io/msr3d.hpp); this program only loops, writes and reports.
//   actiond-import msr3d SRC_DIR OUT_DIR [--depth-scale S] [--continuous [--seed N]]
// --continuous: per subject, one recording of all that subject's clips one after the other in a
// seeded shuffled order, each frame's truth naming the clip's action, and a manifest entry with
// the per-person segments as actiond-synth scene writes them: the only real data for
// actiond-eval continuous.
#include "actiond/core/error.hpp"
#include "actiond/io/msr3d.hpp"
#include "actiond/io/rgbd_file.hpp"
#include "common/cli.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace actiond;

namespace {

io::RgbdHeader msr3d_header(const std::string& metadata) {
  io::RgbdHeader h;
  h.intrinsics = io::msr3d_intrinsics();
  h.depth_unit_m = 0.001f;
  h.has_depth = true;
  h.has_color = false;  // MSR Action3D has no colour
  h.fps = io::kMsr3dFps;
  h.metadata_json = metadata;
  return h;
}

// Writes the manifest last and renames it into place, so a reader never sees half of one.
bool write_manifest(const fs::path& out, const nlohmann::json& manifest) {
  const fs::path tmp = out / "manifest.json.tmp";
  {
    std::ofstream m(tmp);
    m << manifest.dump(1) << "\n";
    if (!m) {
      std::fprintf(stderr, "actiond-import: cannot write %s\n", tmp.c_str());
      return false;
    }
  }
  fs::rename(tmp, out / "manifest.json");
  return true;
}

// One recording per subject: its clips in a shuffled order (std::mt19937_64 with `seed`, so the
// order is the same on every machine), frames renumbered and re-timed at 15 fps without gaps, the
// person's instance id 1 throughout (MSR clips are pre-segmented: every valid pixel is the
// person). A clip that cannot be read is left out and reported.
int import_continuous(const std::vector<fs::path>& files, const io::Msr3dParams& params, uint64_t seed, const fs::path& out) {
  std::map<std::string, std::vector<fs::path>> by_subject;
  for (const auto& f : files) {
    const std::string stem = f.stem().string();  // aXX_sYY_eZZ_sdepth
    const size_t s = stem.find("_s");
    by_subject[s == std::string::npos ? "unknown" : stem.substr(s + 1, 3)].push_back(f);
  }
  nlohmann::json clips = nlohmann::json::array();
  size_t frames_total = 0, rejected = 0;
  for (auto& [subject, list] : by_subject) {
    std::mt19937_64 rng(seed);
    std::shuffle(list.begin(), list.end(), rng);
    const std::string name = subject + ".rgbd";
    nlohmann::json order = nlohmann::json::array(), segments = nlohmann::json::array();
    io::RgbdWriter w((out / name).string(),
                     msr3d_header(nlohmann::json{{"source", "MSR Action3D (Li, Zhang, Liu, CVPR workshops 2010)"},
                                                 {"generator", "actiond-import msr3d --continuous"},
                                                 {"subject", subject},
                                                 {"seed", seed},
                                                 {"depth_scale_mm", params.depth_scale_mm},
                                                 {"person_mask", "every valid pixel is the person (pre-segmented)"}}
                                      .dump()));
    uint64_t index = 0;
    std::string actor;
    for (const auto& file : list) {
      io::Msr3dClip clip;
      try {
        clip = io::read_msr3d_clip(file.string(), params);
      } catch (const InputError& e) {
        ++rejected;
        std::fprintf(stderr, "actiond-import: rejected %s: %s\n", file.filename().c_str(), e.what());
        continue;
      }
      if (clip.frames.empty()) continue;
      actor = clip.name.actor_name();
      const uint64_t start = index;
      for (Frame& f : clip.frames) {
        f.index = index;
        f.timestamp_ns = int64_t(std::llround(double(index) / io::kMsr3dFps * 1e9));
        ++index;
        w.write(f);
      }
      order.push_back(file.filename().string());
      segments.push_back({{"action", clip.name.action_name()}, {"start_frame", start}, {"end_frame", index}});
    }
    w.close();
    frames_total += index;
    clips.push_back({{"path", name},
                     {"action", "mixed"},
                     {"actor", actor.empty() ? subject : actor},
                     {"rep", 1},
                     {"frames", index},
                     {"clips", order},
                     {"people", {{"1", segments}}}});
    std::printf("  %s: %zu clips, %llu frames\n", name.c_str(), order.size(), (unsigned long long)index);
  }
  nlohmann::json manifest{{"source", "MSR Action3D, continuous"}, {"seed", seed}, {"depth_scale_mm", params.depth_scale_mm},
                          {"clips", clips}};
  if (!write_manifest(out, manifest)) return 1;
  std::printf("msr3d --continuous: %zu files, %zu recordings, %zu frames, %zu rejected -> %s\n", files.size(),
              clips.size(), frames_total, rejected, (out / "manifest.json").c_str());
  return clips.empty() ? 1 : 0;
}

// The options of `actiond-import msr3d`.
struct Msr3dArgs {
  std::string src, out;
  io::Msr3dParams params;
  bool continuous = false;
  uint64_t seed = 1;
};

void add_msr3d_options(CLI::App& sub, Msr3dArgs& o) {
  sub.add_option("SRC_DIR", o.src, "the MSR Action3D depth sequences (aXX_sYY_eZZ_sdepth.mat)")->required();
  sub.add_option("OUT_DIR", o.out, "the folder for the .rgbd clips and manifest.json")->required();
  sub.add_option("--depth-scale", o.params.depth_scale_mm, "millimetres per raw unit (default 5)")
      ->check(CLI::PositiveNumber);
  sub.add_flag("--continuous", o.continuous,
               "one recording per subject (OUT_DIR/sYY.rgbd), the subject's clips concatenated in a shuffled "
               "order, with per-frame truth and segments in the manifest as actiond-synth scene writes them");
  sub.add_option("--seed", o.seed, "the seed of the --continuous order (default 1)");
}

int import_msr3d(const Msr3dArgs& o) {
  const io::Msr3dParams& params = o.params;
  const bool continuous = o.continuous;
  const uint64_t seed = o.seed;
  const fs::path src = o.src, out = o.out;
  if (!fs::is_directory(src)) {
    std::fprintf(stderr, "actiond-import: '%s' is not a folder\n", src.c_str());
    return 1;
  }
  fs::create_directories(out);
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(src))
    if (e.is_regular_file() && e.path().extension() == ".mat") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (continuous) return import_continuous(files, params, seed, out);

  nlohmann::json clips = nlohmann::json::array();
  size_t frames_total = 0, clamped_total = 0;
  std::vector<std::pair<std::string, std::string>> rejected;
  for (const auto& file : files) {
    try {
      io::Msr3dClip clip = io::read_msr3d_clip(file.string(), params);
      const std::string name = clip.name.stem + ".rgbd";
      io::RgbdHeader h;
      h.intrinsics = io::msr3d_intrinsics();
      h.depth_unit_m = 0.001f;
      h.has_depth = true;
      h.has_color = false;  // MSR Action3D has no colour
      h.fps = io::kMsr3dFps;
      h.metadata_json = nlohmann::json{{"source", "MSR Action3D (Li, Zhang, Liu, CVPR workshops 2010)"},
                                       {"file", file.filename().string()},
                                       {"depth_scale_mm", params.depth_scale_mm},
                                       {"person_mask", "every valid pixel is the person (pre-segmented)"}}
                            .dump();
      {
        io::RgbdWriter w((out / name).string(), h);
        for (const Frame& f : clip.frames) w.write(f);
        w.close();
      }
      clips.push_back({{"path", name},
                       {"action", clip.name.action_name()},
                       {"actor", clip.name.actor_name()},
                       {"rep", clip.name.rep},
                       {"frames", clip.frames.size()}});
      frames_total += clip.frames.size();
      clamped_total += clip.clamped;
    } catch (const InputError& e) {
      rejected.emplace_back(file.filename().string(), e.what());
      std::fprintf(stderr, "actiond-import: rejected %s: %s\n", file.filename().c_str(), e.what());
    }
  }
  // The manifest is written last and renamed into place, so a reader never sees half of one.
  nlohmann::json manifest{{"source", "MSR Action3D"},
                          {"depth_scale_mm", params.depth_scale_mm},
                          {"clips", clips}};
  const fs::path tmp = out / "manifest.json.tmp";
  {
    std::ofstream m(tmp);
    m << manifest.dump(1) << "\n";
    if (!m) {
      std::fprintf(stderr, "actiond-import: cannot write %s\n", tmp.c_str());
      return 1;
    }
  }
  fs::rename(tmp, out / "manifest.json");
  std::printf("msr3d: %zu files, %zu clips converted, %zu frames, %zu rejected, %zu pixels clamped -> %s\n",
              files.size(), clips.size(), frames_total, rejected.size(), clamped_total,
              (out / "manifest.json").c_str());
  for (const auto& [f, why] : rejected) std::printf("  rejected %s: %s\n", f.c_str(), why.c_str());
  return clips.empty() ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Converts public data sets into our data-set layout (a folder of .rgbd clips plus manifest.json).",
      "actiond-import"};
  app.require_subcommand(1);
  Msr3dArgs msr3d;
  add_msr3d_options(
      *app.add_subcommand("msr3d", "MSR Action3D depth sequences (SRC_DIR/aXX_sYY_eZZ_sdepth.mat)"), msr3d);
  if (auto code = tools::parse_args(app, argc, argv)) return *code;
  try {
    return import_msr3d(msr3d);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "actiond-import: %s\n", e.what());
    return 1;
  }
}
