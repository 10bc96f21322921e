#include "actiond/io/msr3d.hpp"

#include "actiond/core/error.hpp"
#include "actiond/io/mat_file.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>

namespace actiond::io {

const std::array<const char*, 20> kMsr3dActions = {
    "high_arm_wave", "horizontal_arm_wave", "hammer",       "hand_catch",    "forward_punch",
    "high_throw",    "draw_x",              "draw_tick",    "draw_circle",   "hand_clap",
    "two_hand_wave", "side_boxing",         "bend",         "forward_kick",  "side_kick",
    "jogging",       "tennis_swing",        "tennis_serve", "golf_swing",    "pick_up_and_throw"};

std::string Msr3dName::actor_name() const {
  char b[16];
  std::snprintf(b, sizeof b, "s%02d", actor);
  return b;
}

std::optional<Msr3dName> parse_msr3d_name(const std::string& filename) {
  const std::string n = std::filesystem::path(filename).filename().string();
  // a01_s01_e01_sdepth.mat
  if (n.size() != 22 || n.compare(11, 11, "_sdepth.mat") != 0 || n[0] != 'a' || n[3] != '_' || n[4] != 's' ||
      n[7] != '_' || n[8] != 'e')
    return std::nullopt;
  auto two = [&](size_t at, int& v) {
    if (n[at] < '0' || n[at] > '9' || n[at + 1] < '0' || n[at + 1] > '9') return false;
    v = (n[at] - '0') * 10 + (n[at + 1] - '0');
    return true;
  };
  Msr3dName m;
  if (!two(1, m.action) || !two(5, m.actor) || !two(9, m.rep)) return std::nullopt;
  if (m.action < 1 || m.action > 20 || m.actor < 1 || m.rep < 1) return std::nullopt;
  m.stem = n.substr(0, 11);
  return m;
}

Msr3dClip read_msr3d_clip(const std::string& path, const Msr3dParams& params) {
  Msr3dClip clip;
  auto name = parse_msr3d_name(path);
  if (!name)
    throw InputError("MSR Action3D file '" + path + "': name is not aXX_sYY_eZZ_sdepth.mat with action 01..20");
  if (!(params.depth_scale_mm > 0)) throw InputError("MSR Action3D: depth scale must be > 0 mm per unit");
  clip.name = *name;
  const MatArray depth = read_mat_variable(path, "depth");
  const auto& d = depth.dims;
  const CameraIntrinsics k = msr3d_intrinsics();
  if (d.size() < 2 || d.size() > 3 || d[0] != size_t(k.height) || d[1] != size_t(k.width))
    throw InputError("MSR Action3D file '" + path + "': 'depth' has dimensions " +
                     [&] {
                       std::string s;
                       for (size_t i = 0; i < d.size(); ++i) s += (i ? " x " : "") + std::to_string(d[i]);
                       return s;
                     }() +
                     ", expected 240 x 320 x T");
  const size_t frames = d.size() == 3 ? d[2] : 1, rows = d[0], cols = d[1];
  if (frames == 0) throw InputError("MSR Action3D file '" + path + "': 'depth' has no frames");
  clip.frames.resize(frames);
  for (size_t t = 0; t < frames; ++t) {
    Frame& f = clip.frames[t];
    f.index = t;
    f.timestamp_ns = int64_t(std::llround(double(t) * 1e9 / kMsr3dFps));
    f.depth.resize(int(cols), int(rows));
    f.depth.unit_m = 0.001f;
    f.truth.instance.assign(rows * cols, 0);
    const float* page = depth.values.data() + t * rows * cols;
    for (size_t c = 0; c < cols; ++c)
      for (size_t r = 0; r < rows; ++r) {
        const float raw = page[c * rows + r];  // column-major
        if (!(raw > 0)) continue;               // 0 = background; NaN and negatives are no measurement
        double mm = std::round(raw * params.depth_scale_mm);
        if (mm < 1) continue;
        if (mm > 65535) mm = 65535, ++clip.clamped;
        const size_t i = r * cols + c;
        f.depth.data[i] = uint16_t(mm);
        f.truth.instance[i] = 1;
      }
    f.truth.people = {PersonTruth{1, clip.name.action_name(), {}}};
  }
  return clip;
}

}  // namespace actiond::io
