// actiond-bench rgbd: writing and reading VGA depth + colour frames in the .rgbd container, per
// codec and level, on one core: frames/s (thread CPU time, and wall time, which on a shared
// machine includes waiting for the CPU) and bytes per frame against raw. Content is real when the
// kinect-person-turning frames are found (640x480 Kinect depth in mm + colour decoded from JPEG),
// else a synthetic smooth depth with noise and a textured colour.
#include "actiond/io/image_file.hpp"
#include "actiond/io/rgbd_codec.hpp"
#include "actiond/io/rgbd_file.hpp"
#include "bench/bench_util.hpp"
#include "common/subcommands.hpp"

#include <nlohmann/json.hpp>

#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace {

using namespace actiond::bench;

namespace fs = std::filesystem;
using actiond::Frame;
using namespace actiond::io;


// The real person-turning sequence: `given` (the sequence's folder), else the shared data's.
std::string find_kinect(const std::string& given) {
  for (const std::string& c : {given, find_shared_data() + "/kinect-person-turning"})
    if (!c.empty() && fs::exists(fs::path(c) / "0000000000_depth.png")) return c;
  return "";
}

// Up to `n` distinct frames of content.
std::vector<Frame> load_frames(const std::string& dir, int n, std::string& content) {
  std::vector<Frame> frames;
  if (!dir.empty()) {
    for (int i = 0; i < n; ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "%010d", i);
      const auto depth_path = fs::path(dir) / (std::string(name) + "_depth.png");
      if (!fs::exists(depth_path)) break;
      Image16 d = read_png16(depth_path.string());
      Image8 c = read_image8((fs::path(dir) / (std::string(name) + ".jpg")).string(), 3);
      Frame f;
      f.depth.width = d.width, f.depth.height = d.height, f.depth.unit_m = 0.001f,
      f.depth.data = std::move(d.data);
      f.color.width = c.width, f.color.height = c.height, f.color.data = std::move(c.data);
      frames.push_back(std::move(f));
    }
    content = "kinect-person-turning (" + std::to_string(frames.size()) + " real frames, cycled): " + dir;
    return frames;
  }
  // Synthetic: a tilted wall and a person-sized blob, Kinect-like noise growing with depth, holes.
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.f, 1.f);
  for (int i = 0; i < std::min(n, 10); ++i) {
    Frame f;
    f.depth.resize(640, 480);
    f.color.resize(640, 480);
    for (int y = 0; y < 480; ++y)
      for (int x = 0; x < 640; ++x) {
        const float dx = float(x - 300 - 3 * i), dy = float(y - 260);
        const bool person = dx * dx / 9000.f + dy * dy / 40000.f < 1.f;
        float z = person ? 1000.f + 0.002f * (dx * dx) : 2500.f + 0.8f * float(y) - 0.3f * float(x);
        z += noise(rng) * 2.85e-6f * z * z;  // Kinect depth noise ~ 2.85e-3 z^2 (m)
        const bool hole = (x > 330 + 3 * i && x < 350 + 3 * i && person) || (noise(rng) > 2.6f);
        f.depth.data[size_t(y) * 640 + x] = hole ? 0 : uint16_t(z);
        uint8_t* c = f.color.at(y, x);
        const float shade = person ? 0.6f + 0.2f * std::sin(0.05f * float(x + y)) : 0.8f - 0.0005f * float(y);
        for (int k = 0; k < 3; ++k)
          c[k] = uint8_t(std::clamp(255.f * shade * (0.8f + 0.1f * float(k)) + 4.f * noise(rng), 0.f, 255.f));
      }
    frames.push_back(std::move(f));
  }
  content = "synthetic smooth depth with white Kinect-like noise (used when kinect-person-turning is absent)";
  return frames;
}

struct Config {
  std::string name;
  RgbdCodec codec;
  int level;
};

struct RgbdArgs {
  std::string json_path, data_dir, out_dir = "/tmp";
  int frames_n = 150;
};

int bench_rgbd(const RgbdArgs& a) {
  const std::string &json_path = a.json_path, &data_dir = a.data_dir, &out_dir = a.out_dir;
  const int frames_n = std::max(1, a.frames_n);
  std::string content;
  std::vector<Frame> source = load_frames(data_dir == "synthetic" ? "" : find_kinect(data_dir), 30, content);
  if (source.empty()) throw std::runtime_error("no frames to measure");
  const int w = source[0].depth.width, h = source[0].depth.height;
  const double raw = double(w) * h * 5;  // 2 bytes depth + 3 bytes colour per pixel
  std::printf("rgbd: %d frames %dx%d depth+colour per run, %s\n", frames_n, w, h, content.c_str());
  std::printf(
      "raw %.0f bytes/frame; write = filter + compress + CRC + fwrite/fflush (page cache); read = "
      "fread + CRC + decompress + unfilter\n\n",
      raw);
  std::printf("%-10s %10s %7s %9s %9s %9s %9s %10s %10s\n", "codec", "bytes/fr", "x raw", "depth x",
              "colour x", "write f/s", "read f/s", "write wall", "read wall");

  const std::vector<Config> configs = {
      {"none", RgbdCodec::None, 0},        {"lz4", RgbdCodec::Lz4, 0},
      {"zstd 3", RgbdCodec::Zstd, 3},      {"zstd 1", RgbdCodec::Zstd, 1},
      {"zstd -5", RgbdCodec::Zstd, -5},    {"zstd -10", RgbdCodec::Zstd, -10},
      {"zstd -20", RgbdCodec::Zstd, -20},  {"zstd -50", RgbdCodec::Zstd, -50},
      {"zstd -100", RgbdCodec::Zstd, -100}};
  nlohmann::json out = {
      {"content", content}, {"frames", frames_n}, {"width", w}, {"height", h}, {"raw_bytes", raw}};
  const auto path = (fs::path(out_dir) / "actiond-bench-rgbd.rgbd").string();
  for (const auto& cfg : configs) {
    RgbdHeader header;
    header.intrinsics = actiond::CameraIntrinsics{w, h, 525.0, 525.0, 319.5, 239.5};
    header.codec = cfg.codec;
    header.zstd_level = cfg.level;
    // Per-stream sizes from the section codec itself (the filters and codec the writer uses).
    RgbdSectionCodec sections;
    sections.set_codec(cfg.codec, cfg.level);
    ByteBuffer buf;
    double depth_bytes = 0, color_bytes = 0;
    for (const auto& f : source) {
      buf.clear();
      sections.encode(RgbdFilter::Delta16, f.depth.data.data(), f.depth.data.size() * 2, w, h, buf);
      depth_bytes += double(buf.size);
      buf.clear();
      sections.encode(RgbdFilter::DeltaRgb8, f.color.data.data(), f.color.data.size(), w, h, buf);
      color_bytes += double(buf.size);
    }
    depth_bytes /= double(source.size()), color_bytes /= double(source.size());

    Frame f;
    double c0 = thread_cpu_s(), t0 = wall_s();
    uint64_t bytes = 0;
    {
      RgbdWriter writer(path, header);
      for (int i = 0; i < frames_n; ++i) {
        Frame& s = source[size_t(i) % source.size()];
        s.timestamp_ns = int64_t(i) * 33'333'333, s.index = uint64_t(i);
        writer.write(s);
      }
      writer.close();
      bytes = writer.bytes_written();
    }
    const double write_cpu = thread_cpu_s() - c0, write_wall = wall_s() - t0;
    c0 = thread_cpu_s(), t0 = wall_s();
    size_t read_n = 0;
    {
      RgbdReader reader(path);
      while (reader.next(f)) ++read_n;
    }
    const double read_cpu = thread_cpu_s() - c0, read_wall = wall_s() - t0;
    if (read_n != size_t(frames_n))
      throw std::runtime_error("read back " + std::to_string(read_n) + " frames");
    const double per_frame = double(bytes) / frames_n;
    std::printf("%-10s %10.0f %7.2f %9.2f %9.2f %9.0f %9.0f %10.0f %10.0f\n", cfg.name.c_str(), per_frame,
                raw / per_frame, double(w) * h * 2 / depth_bytes, double(w) * h * 3 / color_bytes,
                frames_n / write_cpu, frames_n / read_cpu, frames_n / write_wall, frames_n / read_wall);
    out["codecs"].push_back({{"codec", cfg.name},
                             {"bytes_per_frame", per_frame},
                             {"ratio_vs_raw", raw / per_frame},
                             {"depth_ratio", double(w) * h * 2 / depth_bytes},
                             {"color_ratio", double(w) * h * 3 / color_bytes},
                             {"write_fps_cpu", frames_n / write_cpu},
                             {"read_fps_cpu", frames_n / read_cpu},
                             {"write_fps_wall", frames_n / write_wall},
                             {"read_fps_wall", frames_n / read_wall}});
  }
  fs::remove(path);
  std::printf("\nf/s: frames per second of thread CPU time on one core; wall: per second of elapsed time.\n");
  if (!json_path.empty()) {
    std::ofstream(json_path) << out.dump(2) << "\n";
    std::printf("wrote %s\n", json_path.c_str());
  }
  return 0;
}

void add_rgbd_options(CLI::App& sub, RgbdArgs& a) {
  sub.add_option("--frames", a.frames_n, "frames per codec (default 150)");
  sub.add_option("--data", a.data_dir, "KINECT_DIR, or synthetic (default: kinect-person-turning if found)");
  sub.add_option("--out", a.out_dir, "folder for the files written (default /tmp)");
  sub.add_option("--json", a.json_path, "also write the figures as JSON");
}

const actiond::tools::Register reg("rgbd",
                                   "write/read .rgbd VGA depth+colour: frames/s per codec, bytes vs raw",
                                   actiond::tools::options_then(add_rgbd_options, bench_rgbd));

}  // namespace
