#pragma once
// A data set's manifest.json (DESIGN.md contract, written by actiond-synth and actiond-import):
//   {"clips": [{"path", "action", "actor", "rep", "frames"}]}, paths relative to the manifest.
#include <string>
#include <vector>

namespace actiond::recognition {

struct ManifestClip {
  std::string path;    // resolved against the manifest's folder
  std::string action;
  std::string actor;   // a string or a number in the file
  int rep = 0;
  int frames = 0;
};

// Throws InputError naming the file, the clip index and the field.
std::vector<ManifestClip> read_manifest(const std::string& path);

}  // namespace actiond::recognition
