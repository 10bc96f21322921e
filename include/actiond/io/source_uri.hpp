#pragma once
// The URI that names a source everywhere (config `input`, `--input`):
//   openni://            first OpenNI2 device          openni://SERIAL   a device by serial
//   openni://Dummy       OpenNI2's synthetic device    FILE.oni          OpenNI2 playback
//   FILE.rgbd            our container                 FILE.pcd or DIR   PCD file(s)
//   tum:DIR              TUM RGB-D folder              seq:DIR           colour+depth image sequence
//   synth:k=v,...        live synthetic scene (handled by the app, which knows the sim module)
#include "actiond/io/frame_source.hpp"

#include <map>
#include <memory>
#include <string>

namespace actiond::io {

struct SourceUri {
  std::string scheme;  // "openni", "oni", "rgbd", "pcd", "tum", "seq", "synth"
  std::string target;  // path, device serial, or "" for the first device
  std::map<std::string, std::string> options;  // from "?k=v&k2=v2" (or "synth:k=v,k2=v2")
};

// Parses a URI; throws InputError naming the URI and what was expected.
SourceUri parse_source_uri(const std::string& uri);

// Options every source may honour.
struct SourceOptions {
  bool paced = false;          // file sources: deliver at the recorded rate (false = as fast as possible)
  bool loop = false;           // file sources: start again at the end
  // Paced file sources: like a live camera, drop (and count) the frames the pipeline is not ready
  // for, instead of slowing the playback down; what a capacity measurement needs.
  bool drop_when_behind = false;
  int width = 640, height = 480, fps = 30;  // live cameras: requested mode
  double stall_timeout_s = 2.0;  // live cameras: no frame for this long = stalled, reconnect
};

// Opens any io source (every scheme but "synth"); throws InputError when it cannot.
std::unique_ptr<FrameSource> open_source(const SourceUri& uri, const SourceOptions& options);

}  // namespace actiond::io
