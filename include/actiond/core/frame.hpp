#pragma once
// One RGB-D frame as it leaves a FrameSource: depth and registered colour (either may be absent),
// with optional ground truth.
#include "actiond/core/annotation.hpp"
#include "actiond/core/image.hpp"

#include <cstdint>

namespace actiond {

struct Frame {
  int64_t timestamp_ns = 0;  // source time: capture time for cameras, recorded time for files
  uint64_t index = 0;        // running number from the source
  DepthImage depth;
  ColorImage color;  // registered to depth: same width and height when both are present
  Annotation truth;

  double seconds() const { return timestamp_ns * 1e-9; }
  bool operator==(const Frame&) const = default;
};

}  // namespace actiond
