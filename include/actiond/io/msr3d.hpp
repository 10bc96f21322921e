#pragma once
// MSR Action3D depth sequences (Li, Zhang, Liu, "Action recognition based on a bag of 3D points",
// CVPR workshops 2010), as MATLAB files `aXX_sYY_eZZ_sdepth.mat` (action, subject, repetition)
// holding `depth` [240 320 T] (rows x cols x frames). The person is already cut out: 0 = background.
// A clip becomes frames with depth in millimetres (raw value x depth_scale_mm, rounded, clamped to
// uint16; the raw unit is not documented, x 5 fits the skeleton joints), no colour, 15 fps times, and
// a person-mask annotation: every valid pixel is instance 1, truth.people = {id 1, action}.
#include "actiond/core/camera_intrinsics.hpp"
#include "actiond/core/frame.hpp"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace actiond::io {

// Action names in the data set's order (index 0 = action 01, high arm wave).
extern const std::array<const char*, 20> kMsr3dActions;
constexpr double kMsr3dFps = 15.0;
// Kinect SDK nominal camera at 320x240.
inline CameraIntrinsics msr3d_intrinsics() { return {320, 240, 285.6, 285.6, 160.0, 120.0}; }

struct Msr3dName {
  int action = 0, actor = 0, rep = 0;  // 1-based numbers from the name
  std::string stem;                    // "a01_s01_e01"
  std::string action_name() const { return kMsr3dActions[size_t(action - 1)]; }
  std::string actor_name() const;      // "s01"
};
// Parses "aXX_sYY_eZZ_sdepth.mat" (any folder before it); nullopt for other names or an action out of 1..20.
std::optional<Msr3dName> parse_msr3d_name(const std::string& filename);

struct Msr3dParams {
  double depth_scale_mm = 5.0;  // millimetres per raw unit
};

struct Msr3dClip {
  Msr3dName name;
  std::vector<Frame> frames;
  size_t clamped = 0;  // pixels above 65535 mm, clamped
};

// Reads one clip; throws InputError naming the file and what is wrong (a bad name, a truncated or
// corrupt MAT-file, no `depth` variable, dimensions other than 240 x 320 x T).
Msr3dClip read_msr3d_clip(const std::string& path, const Msr3dParams& params = {});

}  // namespace actiond::io
