// actiond-bench readers: frames per second of each file reader on one core, on the real data in
// ../shared/data (thread CPU time, and wall time, which on a shared machine includes waiting for the
// CPU). Each reader runs for about --seconds (default 1.5) over its data set, looping:
//   pcd_compressed  PcdReader on pcd-desk (640x480 organised, binary_compressed LZF)
//   pcd_binary      the same clouds re-written by the bench as DATA binary
//   pcd_ascii       the same clouds re-written by the bench as DATA ascii
//   pcd_source      PcdSource over pcd-desk: read + depth and colour images
//   seq             ImageSequenceSource over kinect-person-turning (JPEG colour, PNG depth, JPEG mask)
//   tum             TumSource over tum-frame (PNG colour + PNG depth)
//   msr3d           read_msr3d_clip over MSR Action3D .mat files (zlib, 320x240 depth + masks), per frame
//   actiond-bench readers [--data DIR] [--seconds S] [--json FILE]
#include "actiond/io/image_sequence_source.hpp"
#include "actiond/io/msr3d.hpp"
#include "actiond/io/pcd_reader.hpp"
#include "actiond/io/pcd_source.hpp"
#include "actiond/io/tum_source.hpp"
#include "bench/bench_util.hpp"
#include "common/subcommands.hpp"

#include <nlohmann/json.hpp>

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace actiond::bench;

namespace fs = std::filesystem;
using namespace actiond;


struct Result {
  std::string name, data;
  long frames = 0;
  double cpu_s = 0, wall_s = 0, megapixels = 0;
};

// Runs `step` (one frame per call; returns the pixels or points it produced) for about `seconds`.
Result run(const std::string& name, const std::string& data, double seconds, const std::function<long()>& step) {
  Result r{name, data};
  step();  // warm-up: buffers, page cache
  const double c0 = thread_cpu_s(), w0 = wall_s();
  double px = 0;
  do {
    px += double(step());
    ++r.frames;
  } while (thread_cpu_s() - c0 < seconds);
  r.cpu_s = thread_cpu_s() - c0, r.wall_s = wall_s() - w0, r.megapixels = px / 1e6;
  std::printf("  %-15s %8.1f frames/s cpu %8.1f wall  (%ld frames, %.2f Mpx/s)  %s\n", name.c_str(),
              r.frames / r.cpu_s, r.frames / r.wall_s, r.frames, r.megapixels / r.cpu_s, data.c_str());
  return r;
}

void write_pcd(const fs::path& p, const PointCloud& c, bool ascii) {
  std::ofstream f(p, std::ios::binary);
  f << "VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH " << c.width << "\nHEIGHT "
    << c.height << "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << c.size() << "\nDATA " << (ascii ? "ascii" : "binary")
    << "\n";
  char line[96];
  for (size_t i = 0; i < c.size(); ++i) {
    const uint32_t rgb = uint32_t(c.r[i]) << 16 | uint32_t(c.g[i]) << 8 | c.b[i];
    if (ascii) {
      if (c.valid(i))
        std::snprintf(line, sizeof line, "%.8g %.8g %.8g %u\n", double(c.x[i]), double(c.y[i]), double(c.z[i]), rgb);
      else
        std::snprintf(line, sizeof line, "nan nan nan %u\n", rgb);
      f << line;
    } else {
      f.write(reinterpret_cast<const char*>(&c.x[i]), 4);
      f.write(reinterpret_cast<const char*>(&c.y[i]), 4);
      f.write(reinterpret_cast<const char*>(&c.z[i]), 4);
      f.write(reinterpret_cast<const char*>(&rgb), 4);
    }
  }
}

struct ReadersArgs {
  std::string data_arg, json_path;
  double seconds = 1.5;
};

int bench_readers(const ReadersArgs& a) {
  const std::string &data_arg = a.data_arg, &json_path = a.json_path;
  const double seconds = a.seconds;
  const std::string root = find_shared_data(data_arg);
  if (root.empty()) {
    std::fprintf(stderr, "actiond-bench readers: no data folder (give --data DIR or set ACTIOND_DATA)\n");
    return 1;
  }
  std::printf("readers on one core, %.1f s each, data %s\n", seconds, root.c_str());
  std::vector<Result> results;
  const fs::path d(root);

  if (fs::exists(d / "pcd-desk")) {
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(d / "pcd-desk"))
      if (e.path().extension() == ".pcd") files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    io::PcdReader reader;
    PointCloud cloud;
    size_t k = 0;
    auto read_all = [&](const std::vector<std::string>& list) {
      return [&, list] {
        reader.read(list[k++ % list.size()], cloud);
        return long(cloud.size());
      };
    };
    results.push_back(run("pcd_compressed", "pcd-desk 640x480", seconds, read_all(files)));
    // The same clouds as binary and ascii, written once into a scratch folder.
    const fs::path tmp = fs::temp_directory_path() / ("actiond-bench-readers-" + std::to_string(getpid()));
    fs::create_directories(tmp);
    std::vector<std::string> bin, asc;
    for (size_t i = 0; i < files.size(); ++i) {
      reader.read(files[i], cloud);
      bin.push_back((tmp / ("b" + std::to_string(i) + ".pcd")).string());
      asc.push_back((tmp / ("a" + std::to_string(i) + ".pcd")).string());
      write_pcd(bin.back(), cloud, false);
      write_pcd(asc.back(), cloud, true);
    }
    results.push_back(run("pcd_binary", "pcd-desk as DATA binary", seconds, read_all(bin)));
    results.push_back(run("pcd_ascii", "pcd-desk as DATA ascii", seconds, read_all(asc)));
    fs::remove_all(tmp);
    io::SourceOptions o;
    o.loop = true;
    io::PcdSource src((d / "pcd-desk").string(), o);
    Frame f;
    results.push_back(run("pcd_source", "pcd-desk -> depth + colour", seconds, [&] {
      src.next(f);
      return long(f.depth.data.size());
    }));
  }
  if (fs::exists(d / "kinect-person-turning")) {
    io::SourceOptions o;
    o.loop = true;
    io::ImageSequenceSource src((d / "kinect-person-turning").string(), o);
    Frame f;
    results.push_back(run("seq", "kinect-person-turning 640x480 + masks", seconds, [&] {
      src.next(f);
      return long(f.depth.data.size());
    }));
  }
  if (fs::exists(d / "tum-frame")) {
    io::SourceOptions o;
    o.loop = true;
    io::TumSource src((d / "tum-frame").string(), o);
    Frame f;
    results.push_back(run("tum", "tum-frame 640x480", seconds, [&] {
      src.next(f);
      return long(f.depth.data.size());
    }));
  }
  if (fs::exists(d / "msr-action3d" / "depth")) {
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(d / "msr-action3d" / "depth"))
      if (e.path().extension() == ".mat") files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    // Clip by clip, counted per frame (a clip is 13..76 frames).
    size_t k = 0;
    long pending = 0;
    io::Msr3dClip clip;
    results.push_back(run("msr3d", "MSR Action3D .mat 320x240", seconds, [&] {
      if (pending == 0) {
        clip = io::read_msr3d_clip(files[k++ % files.size()]);
        pending = long(clip.frames.size());
      }
      --pending;
      return long(320 * 240);
    }));
  }

  if (!json_path.empty()) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& r : results)
      j.push_back({{"reader", r.name},
                   {"data", r.data},
                   {"frames", r.frames},
                   {"cpu_s", r.cpu_s},
                   {"wall_s", r.wall_s},
                   {"fps_cpu", r.frames / r.cpu_s},
                   {"fps_wall", r.frames / r.wall_s},
                   {"mpx_per_s_cpu", r.megapixels / r.cpu_s}});
    std::ofstream(json_path) << nlohmann::json{{"bench", "readers"}, {"results", j}}.dump(1) << "\n";
    std::printf("wrote %s\n", json_path.c_str());
  }
  return 0;
}

void add_readers_options(CLI::App& sub, ReadersArgs& a) {
  sub.add_option("--data", a.data_arg, "the real data sets (default: ../shared/data or $ACTIOND_DATA)");
  sub.add_option("--seconds", a.seconds, "seconds per reader (default 1.5)")
      ->check(actiond::tools::at_least(0.0));
  sub.add_option("--json", a.json_path, "also write the figures as JSON");
}

actiond::tools::Register reg("readers", "frames/s of the PCD, seq, TUM and MSR Action3D readers",
                             actiond::tools::options_then(add_readers_options, bench_readers));

}  // namespace
