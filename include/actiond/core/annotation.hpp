#pragma once
// Ground truth carried beside a frame: written by the synthetic world and by importers (person
// masks), stored in .rgbd annotation blocks, read by evaluation tools and by `--masks` runs.
#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace actiond {

struct PersonTruth {
  uint32_t id = 0;         // instance id, the same value as in Annotation::instance
  std::string action;      // action label at this frame ("" = none)
  std::vector<Eigen::Vector3f> joints;  // camera frame, metres (may be empty)
  bool operator==(const PersonTruth&) const = default;
};

struct Annotation {
  std::vector<PersonTruth> people;
  // Per pixel instance id (row-major, depth resolution): 0 = no person. Empty when absent.
  std::vector<uint16_t> instance;
  // Per pixel true 3D scene flow, camera frame, m/s, 3 floats per pixel (x, y, z).
  // Empty when absent; NaN where no surface is seen.
  std::vector<float> flow;

  bool empty() const { return people.empty() && instance.empty() && flow.empty(); }
  bool operator==(const Annotation&) const = default;
};

}  // namespace actiond
